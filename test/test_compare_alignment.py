# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Edge-exact alignment: the comparison takes the opening edge from the plant's valve_state."""

import pytest

from hydraulic_axis.compare import compare, compare_run, load_trace
from hydraulic_axis.compare.bag_loader import RECEPTION_EDGE_NOTE, write_bag
from hydraulic_axis.compare.loaders import from_model, Recording
from hydraulic_axis.model import load_preset, simulate
from hydraulic_axis.model.valve_program import ValveProgram
from hydraulic_axis.paths import config_dir

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

OLD_TOPICS = ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b', 'valve_command')


@pytest.fixture(scope='module')
def model_trace():
    return from_model(simulate(load_preset('paper_simulation'), ValveProgram(), 3.0))


@pytest.mark.slow
def test_valve_state_gives_the_applied_edge_whatever_the_delay(tmp_path, model_trace):
    direct = compare(model_trace).to_dict()
    for i, latency in enumerate((0, 3_700_000, 11_000_000)):
        write_bag(model_trace, tmp_path / f'bag{i}', latency_ns=latency)
        trace = load_trace(tmp_path / f'bag{i}')
        assert RECEPTION_EDGE_NOTE not in trace.notes
        report = compare(trace).to_dict()
        assert report['events']['simulation']['t_open_s'] == pytest.approx(1.0, abs=1e-12)
        assert report['events']['simulation']['edge_from'] == 'valve'
        for name, row in direct['features'].items():
            assert report['features'][name]['simulated'] == pytest.approx(
                row['simulated'], abs=1e-9), name


def test_recording_that_starts_late_keeps_the_edge(tmp_path, model_trace):
    """The first 0.3 s lost (recorder subscribed late): same edge, same features."""
    k = 300
    cut = Recording(model_trace.t[k:], {n: v[k:] for n, v in model_trace.signals.items()}, 'cut')
    write_bag(cut, tmp_path / 'bag', latency_ns=2_000_000)
    late = compare(load_trace(tmp_path / 'bag')).to_dict()
    direct = compare(model_trace).to_dict()
    assert late['events']['simulation']['t_open_s'] == pytest.approx(0.7, abs=1e-12)
    for name, row in direct['features'].items():
        assert late['features'][name]['simulated'] == pytest.approx(row['simulated'],
                                                                    abs=1e-9), name


def test_bag_without_valve_state_compares_with_a_loud_note(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag', latency_ns=6_000_000, topics=OLD_TOPICS)
    old = load_trace(tmp_path / 'bag')
    assert old.notes[0] == RECEPTION_EDGE_NOTE
    report = compare(old)
    ev = report.to_dict()['events']['simulation']
    # reception times: the edge lands 6 ms after the plant applied it
    assert ev['t_open_s'] == pytest.approx(1.006, abs=1e-9)
    assert RECEPTION_EDGE_NOTE in report.markdown()


@pytest.mark.slow
def test_run_comparison_has_a_column_per_preset(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag')
    report = compare_run(tmp_path / 'bag', config_dir() / 'paper_simulation.yaml',
                         out_dir=tmp_path,
                         presets=('paper_simulation', 'lab_rig'))
    data = report.to_dict()
    assert [c['name'] for c in data['columns']] == ['paper_simulation', 'lab_rig']
    assert data['features'] == data['columns'][0]['features']
    pump = data['columns'][1]['features']
    assert pump['flow_a_lpm']['label'] == 'boundary condition'
    assert data['features']['flow_a_lpm']['label'] == 'fitted'
    assert data['features']['p_a_end_bar']['label'] == 'boundary condition'
    assert data['features']['p_a_peak_bar']['label'] == 'predicted'
    table = report.table()
    head = table.splitlines()[0]
    assert head.count('paper_simulation') == 1 and head.count('lab_rig') == 1
    assert '| p_b_motion_bar | bar | 6.500 |' in table
    md = (tmp_path / 'report.md').read_text()
    assert 'What the simulated values are' in md and 'Instruments applied' in md
    assert (tmp_path / 'comparison.png').stat().st_size > 10_000
    assert report.passed == report.columns[0].passed


def test_run_comparison_skips_a_preset_identical_to_the_run(tmp_path, model_trace):
    write_bag(model_trace, tmp_path / 'bag')
    mine = tmp_path / 'mine.yaml'
    mine.write_text((config_dir() / 'paper_simulation.yaml').read_text())
    report = compare_run(tmp_path / 'bag', mine, presets=('paper_simulation', 'lab_rig'))
    assert [r.preset for r in report.columns] == ['mine', 'lab_rig']
