# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Start-up and shutdown helpers of the node processes, each in a fresh interpreter."""

import subprocess
import sys
import textwrap

import pytest

from hydraulic_axis import yamlutil
from hydraulic_axis.testing import isolated_domain, NodeProcess, wait_for


def python(code, timeout=120):
    return subprocess.run([sys.executable, '-c', textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=timeout, stdin=subprocess.DEVNULL)


def test_the_model_loads_without_scipy_and_coverage_and_steps_the_same():
    """without_blas: numba's BLAS check (import scipy.linalg) is skipped; the kernel's results
    are bit for bit those of a process that made the check; coverage is importable after."""
    code = """
        import sys
        from hydraulic_axis.model.jit import without_blas
        skip = sys.argv[1] == 'skip' if len(sys.argv) > 1 else {skip}
        print(without_blas() if skip else 'checked')
        from hydraulic_axis.model import load_preset, Plant
        plant = Plant(load_preset('lab_rig'), 1e-3)
        values = [plant.step(1.0 if k > 10 else 0.0) for k in range(300)]
        print('scipy.linalg' in sys.modules, 'coverage' in sys.modules)
        print(repr([(s.x, s.p_a, s.p_b) for s in values[-3:]]))
        import coverage  # still importable once numba is loaded
        print(coverage.__name__)
    """
    # lab_rig's fitted friction weighting comes from its disk cache (model/zielke.py: the fit
    # itself imports scipy); this session's cache directory is the children's too
    from hydraulic_axis.model import load_preset
    load_preset('lab_rig').to_array()
    skipped = python(code.format(skip=True))
    checked = python(code.format(skip=False))
    assert skipped.returncode == 0 and checked.returncode == 0, skipped.stderr + checked.stderr
    s_lines, c_lines = skipped.stdout.splitlines(), checked.stdout.splitlines()
    assert s_lines[0] == 'True' and c_lines[0] == 'checked'
    assert s_lines[1] == 'False False'   # neither scipy.linalg nor coverage imported
    assert c_lines[1] == 'True False'    # numba's BLAS check imports scipy.linalg
    assert s_lines[2] == c_lines[2]
    assert s_lines[3] == 'coverage'


def test_without_blas_is_refused_once_numba_is_set_up():
    result = python("""
        from hydraulic_axis.model import load_preset, Plant
        Plant(load_preset('paper_simulation'), 1e-3).step(0.0)
        from hydraulic_axis.model.jit import without_blas
        print(without_blas())
    """)
    assert result.stdout.strip() == 'False', result.stderr


def test_teardown_watchdog_exits_with_the_status():
    result = python("""
        import time
        from hydraulic_axis.ros.util import exit_if_teardown_hangs
        exit_if_teardown_hangs(3, timeout=0.2)
        time.sleep(60)   # a hung teardown
    """, timeout=60)
    assert result.returncode == 3
    assert 'were not destroyed within 0.2 s; exiting with status 3' in result.stderr


def test_hard_teardown_watchdog_ends_a_hang_that_holds_the_gil():
    """A teardown blocked in C with the GIL held (as rclpy's destroy calls are): the Python
    timer cannot run, the hard watchdog ends the process and says where it hung."""
    result = python("""
        import ctypes
        from hydraulic_axis.ros.util import exit_if_teardown_hangs
        exit_if_teardown_hangs(3, timeout=0.2, hard=True)
        ctypes.PyDLL(None).sleep(60)   # a C call that keeps the GIL: a hung destroy
    """, timeout=60)
    assert result.returncode == 1, result.stderr
    assert 'Timeout (0:00:02.200000)!' in result.stderr, result.stderr
    assert 'line 5 in <module>' in result.stderr, result.stderr   # the hung call
    assert 'were not destroyed' not in result.stderr, result.stderr


def test_teardown_watchdog_cancelled_fires_neither_timer():
    result = python("""
        import time
        from hydraulic_axis.ros.util import exit_if_teardown_hangs
        exit_if_teardown_hangs(3, timeout=0.2, hard=True).cancel()
        time.sleep(2.6)
        print('alive')
    """, timeout=60)
    assert (result.returncode, result.stdout.strip(), result.stderr) == (0, 'alive', '')


def test_teardown_watchdog_lets_a_quick_exit_keep_its_status():
    result = python("""
        from hydraulic_axis.ros.util import exit_if_teardown_hangs
        exit_if_teardown_hangs(3, timeout=30)
        raise SystemExit(0)
    """)
    assert result.returncode == 0 and result.stderr == ''


def test_wait_exit_returns_none_while_running_and_the_status_after(tmp_path):
    process = NodeProcess('hydraulic-axis', args=['--help'], log_dir=tmp_path)
    try:
        assert process.wait(timeout=60) == 0
        assert process.wait_exit(0.01) == 0
    finally:
        process.stop()
    with isolated_domain() as env:
        _wait_exit_of_a_running_node(env, tmp_path)


def _wait_exit_of_a_running_node(env, tmp_path):
    sleeper = NodeProcess('valve_command_node', env=env, log_dir=tmp_path)  # runs until stopped
    try:
        wait_for(lambda: 'ValveProgram' in sleeper.output(), 60, what='the valve node')
        assert sleeper.wait_exit(0.05) is None
        with pytest.raises(subprocess.TimeoutExpired):
            sleeper.wait(timeout=0.05)
    finally:
        assert sleeper.stop() == 0, sleeper.output()


@pytest.mark.parametrize('text', ['a: 1\nb: [1.5, "x", true, null]\n', '- {q: 1e-3}\n', ''])
def test_yaml_loader_gives_the_same_values_as_pyyaml(text):
    import yaml
    assert yamlutil.safe_load(text) == yaml.safe_load(text)


def test_yaml_errors_are_yaml_errors():
    with pytest.raises(yamlutil.YAMLError):
        yamlutil.safe_load('a: [1, 2\n')


def test_nothing_of_ros_or_numba_to_read_the_interface_or_the_plant_constants():
    result = python("""
        import sys
        from hydraulic_axis.nodes.plant.constants import STEP
        from hydraulic_axis.ros.interface import TIME_RUNS
        print('rclpy' in sys.modules, 'numba' in sys.modules, TIME_RUNS)
    """)
    assert result.stdout.split()[:2] == ['False', 'False'], result.stderr
