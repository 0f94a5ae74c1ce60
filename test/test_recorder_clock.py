# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The recorder's reception clock alone: no rclpy, no DDS."""

from hydraulic_axis.nodes.recorder.clock import ReceptionClock


def test_reception_clock_maps_reception_times_onto_sim_time():
    clock = ReceptionClock()
    assert clock.sim_time(123) == 0 and clock.last_reception == -1
    clock.add(1000, 50_000)
    clock.add(2000, 60_000)
    clock.add(2500, 40_000)
    assert clock.sim_time(999) == 0
    assert clock.sim_time(1000) == 50_000
    assert clock.sim_time(1250) == 52_500
    assert clock.sim_time(2000) == 60_000
    assert clock.sim_time(2400) == 60_000
    assert clock.sim_time(9999) == 40_000
    assert clock.last_reception == 2500
    points = [0, 999, 1000, 1001, 1250, 1999, 2000, 2400, 2499, 2500, 9999]
    assert clock.sim_times(points).tolist() == [clock.sim_time(r) for r in points]
    many = sorted(points * 3 + list(range(900, 2600, 37)))   # the vectorised path
    assert clock.sim_times(many).tolist() == [clock.sim_time(r) for r in many]
    for k in range(3 * ReceptionClock.KEEP):
        clock.add(3000 + k, k)
    assert clock.sim_time(2 ** 62) == 3 * ReceptionClock.KEEP - 1


def test_clock_module_imports_no_rclpy():
    import subprocess
    import sys

    code = ('import sys; import hydraulic_axis.nodes.recorder.clock; '
            'assert not any(m.split(".")[0] == "rclpy" for m in sys.modules), "rclpy imported"')
    subprocess.run([sys.executable, '-c', code], check=True)


def test_publication_clock_gives_the_last_clock_published_before():
    from hydraulic_axis.nodes.recorder.clock import PublicationClock

    clock = PublicationClock()
    assert clock.sim_at([5]).tolist() == [0] and clock.last_source == -1
    for source, sim in ((100, 0), (200, 20), (300, 40)):
        clock.add(source, sim)
    assert clock.last_source == 300
    # a command published between the /clock of 20 and the next one answers 20
    assert clock.sim_at([50, 100, 150, 200, 250, 300, 999]).tolist() == [0, 0, 0, 20, 20, 40, 40]
    # /clock itself: the value before it (its own source timestamp excluded)
    assert clock.sim_at([100, 200, 300], strict=True).tolist() == [0, 0, 20]
