# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Several axes on one power unit (model/multi_axis.py, kernel.axes_step).

One axis is today's model bit for bit; a stiff (constant-pressure) supply makes the axes
independent, equal to single-axis runs bit for bit; on one pump two axes moving together
share its flow; the supply's oil balance closes.
"""

import numpy as np
import pytest

from hydraulic_axis.model import kernel as k
from hydraulic_axis.model.multi_axis import axis_arrays, MultiAxisPlant, simulate_axes
from hydraulic_axis.model.param_specs import ParamError
from hydraulic_axis.model.params import load_preset
from hydraulic_axis.model.plant import Plant

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat


def _program(t_on, t_off, u=1.0):
    return lambda t: u if t_on <= t < t_off else 0.0


def _run_single(params, command, steps):
    plant = Plant(params)
    return [plant.step(command(j * plant.dt)) for j in range(steps)], plant


def _run_multi(axes, commands, steps, supply=None):
    plant = MultiAxisPlant(axes, supply=supply)
    rows = [[] for _ in axes]
    for j in range(steps):
        for i, sample in enumerate(plant.step([c(j * plant.dt) for c in commands])):
            rows[i].append(sample)
    return rows, plant


@pytest.mark.parametrize('preset', ['lab_rig', 'paper_simulation'])
def test_one_axis_is_the_single_axis_model_bit_for_bit(preset):
    params = load_preset(preset)
    command = _program(0.02, 0.3, 1.0)
    single, plant = _run_single(params, command, 500)
    rows, multi = _run_multi([params], [command], 500)
    assert rows[0] == single          # every field of every sample, exactly
    assert np.array_equal(multi.plants[0].state, plant.state)


def test_a_stiff_supply_makes_the_axes_n_single_axis_runs_bit_for_bit():
    lab = load_preset('lab_rig').replace(supply__mode='constant', supply__pressure=150e5)
    paper = load_preset('paper_simulation')
    lumped = lab.replace(line__model='lumped', load__mass=40.0)
    axes = [lab, paper, lumped]
    commands = [_program(0.01, 0.25, 1.0), _program(0.05, 0.2, -1.0), _program(0.0, 0.4, 1.0)]
    rows, multi = _run_multi(axes, commands, 450, supply=lab)
    assert not multi.coupled
    for i, (params, command) in enumerate(zip(axes, commands)):
        unit = params.replace(supply__mode='constant', supply__pressure=150e5)
        single, plant = _run_single(unit, command, 450)
        assert rows[i] == single, f'axis {i}'
        assert np.array_equal(multi.plants[i].state, plant.state), f'axis {i}'
        assert {s.p_s for s in rows[i]} == {150e5}


def _stroke_time(rows, params):
    """First time [s] the piston is within 1 mm of the full stroke."""
    x = axis_arrays(rows)['x']
    t = axis_arrays(rows)['t']
    done = np.nonzero(x >= params.cylinder.stroke - 1e-3)[0]
    return float(t[done[0]]) if len(done) else np.inf


def test_two_axes_on_one_pump_share_its_flow():
    lab = load_preset('lab_rig')
    program = _program(0.0, 3.0, 1.0)
    steps = 3000
    alone, _ = _run_multi([lab, lab], [program, _program(0.0, 0.0)], steps)
    together, plant = _run_multi([lab, lab], [program, program], steps)
    assert plant.coupled
    t_alone = _stroke_time(alone[0], lab)
    t_both = [_stroke_time(together[i], lab) for i in (0, 1)]
    assert np.isfinite(t_alone) and all(np.isfinite(t_both))
    # one pump for two equal axes: each gets about half of its flow while both move
    assert 1.6 * t_alone < t_both[0] < 2.4 * t_alone, (t_alone, t_both)
    assert t_both[0] == pytest.approx(t_both[1], rel=1e-9)
    # the supply sags while they move: below the relief's cracking pressure
    p_s_alone = axis_arrays(alone[0])['p_s']
    p_s_both = axis_arrays(together[0])['p_s']
    mid = slice(int(0.3 * t_alone / plant.dt), int(0.7 * t_alone / plant.dt))
    assert np.all(p_s_both[mid] < lab.supply.relief_pressure)
    assert np.mean(p_s_both[mid]) < np.mean(p_s_alone[mid])


@pytest.mark.slow
def test_an_idle_second_axis_leaves_the_pump_to_the_first_as_if_alone():
    """The coupling against today's single-axis pump model (its supply inside its kernel): with
    the second axis's valve shut, axis 0 moves as alone, the two first-order schemes differing by
    less than the single-axis model's own line-step error, and converging together with the
    line step (100 us -> 25 us)."""
    lab = load_preset('lab_rig')
    program = _program(0.05, 1.2, 1.0)

    def difference(params):
        single, _ = _run_single(params, program, 1500)
        rows, plant = _run_multi([params, params], [program, _program(0.0, 0.0)], 1500)
        assert plant.coupled
        assert np.all(axis_arrays(rows[1])['x'] == params.initial.position)
        a, b = axis_arrays(single), axis_arrays(rows[0])
        return {name: float(np.max(np.abs(a[name] - b[name]))) for name in ('x', 'p_s', 'p_a')}

    coarse = difference(lab)                                    # the preset's 100 us
    fine = difference(lab.replace(line__time_step=0.25 * lab.line.time_step))
    # measured: x 72 um, p_s 4.3 bar, p_a 6.3 bar, in the valve's opening transient (the supply
    # falls from 197 to 1 bar); the single-axis model at 100 us against itself at 25 us: p_s
    # 6.3 bar, p_a 7.5 bar, x 0.13 mm; at 25 us: x 29 um, p_s 1.3 bar, p_a 2.3 bar
    assert coarse['x'] < 1e-4 and coarse['p_s'] < 7e5 and coarse['p_a'] < 7e5, coarse
    for name in coarse:
        assert fine[name] < coarse[name] / 2.0, (name, coarse, fine)   # measured 2.5-3.4


def test_the_supply_oil_balance_closes():
    lab = load_preset('lab_rig').replace(fluid__air_fraction=0.0)
    rows, plant = _run_multi([lab, lab], [_program(0.0, 0.6, 1.0), _program(0.2, 0.8, -1.0)],
                             900)
    bal = plant.supply_balance()
    assert bal.pumped == pytest.approx(900 * plant.dt * lab.pump_flow, rel=1e-12)
    assert bal.drawn == pytest.approx(bal.axes_drawn, rel=1e-12)
    assert bal.relieved > 0.0 and bal.drawn > 0.0
    # the supply node holds what came in and did not leave: V/E' * p_s (no air, no accumulator)
    p_s = plant.supply_sample().p_s
    held = lab.supply.volume / lab.fluid.bulk_modulus * p_s
    assert bal.stored == pytest.approx(held, rel=1e-9)
    # and every axis's own balance still closes (lines and chambers)
    for axis in plant.plants:
        oil = axis.oil_balance()
        scale = max(abs(oil.port_a), abs(oil.port_b), 1e-12)
        assert abs(oil.balance_a - oil.coupling_a) < 1e-9 * scale
        assert abs(oil.balance_b - oil.coupling_b) < 1e-9 * scale


def test_transmission_axes_with_different_line_steps_are_refused_by_name():
    lab = load_preset('lab_rig')
    other = lab.replace(line__time_step=0.5 * lab.line.time_step)
    assert int(Plant(other)._p[k.LINE_STEPS]) == 2 * int(Plant(lab)._p[k.LINE_STEPS])
    with pytest.raises(ParamError, match='line.time_step'):
        MultiAxisPlant([lab, other])


def test_a_bad_command_names_its_axis_and_advances_nothing():
    lab = load_preset('lab_rig')
    plant = MultiAxisPlant([lab, lab])
    before = [p.state for p in plant.plants]
    with pytest.raises(ValueError, match='axis 1'):
        plant.step([0.5, float('nan')])
    with pytest.raises(ValueError, match='one per axis'):
        plant.step([0.5])
    assert plant.t == 0.0
    assert all(np.array_equal(b, p.state) for b, p in zip(before, plant.plants))


def test_simulate_axes_rows_and_supply():
    lab = load_preset('lab_rig')
    rows, supply = simulate_axes([lab, lab], [_program(0.0, 0.1), _program(0.0, 0.1)], 0.2)
    assert [len(r) for r in rows] == [201, 201]
    assert len(supply) == 201
    assert supply[0].p_s == 0.0 and supply[-1].t == pytest.approx(0.2)
    assert supply[-1].p_s == rows[0][-1].p_s == rows[1][-1].p_s


@pytest.mark.slow
def test_two_axes_on_one_pump_match_the_coupled_reference():
    """The coupled kernel against solve_reference_axes (one ODE system, solve_ivp Radau): the
    tolerances the single-axis reference test holds (test_model_reference.py)."""
    from hydraulic_axis.model.reference import solve_reference_axes
    paper = load_preset('paper_simulation').replace(supply__mode='pump')
    other = paper.replace(load__mass=2.0 * paper.load.mass, initial__position=0.1)
    axes = [paper, other]
    edges = [[(0.2, 1.0), (1.6, 0.0)], [(0.5, 1.0), (1.2, -1.0), (2.0, 0.0)]]

    def command(e):
        def u(t):
            value = 0.0
            for te, ue in e:
                if te <= t:
                    value = ue
            return value
        return u

    rows, supply = simulate_axes(axes, [command(e) for e in edges], 2.5)
    t = np.array([s.t for s in supply])
    ref = solve_reference_axes(axes, edges, 2.5, t)
    edge_times = [te for e in edges for te, _ in e]

    def away_from(instants):
        keep = np.ones(len(t), bool)
        for ti in instants:
            keep &= ~((t >= ti) & (t < ti + 0.010))
        return keep

    for i, (trace, r) in enumerate(zip(rows, ref.axes)):
        a = axis_arrays(trace)
        stops = t[np.nonzero(np.diff(np.abs(a['end_stop'])) > 0)[0] + 1]
        keep = away_from(edge_times + list(stops))
        assert np.max(np.abs(a['x'] - r.x)) < 1e-4, f'axis {i}'
        assert np.max(np.abs(a['p_a'] - r.p_a)[keep]) < 0.5e5, f'axis {i}'
        assert np.max(np.abs(a['p_b'] - r.p_b)[keep]) < 0.5e5, f'axis {i}'
    p_s = np.array([s.p_s for s in supply])
    assert np.max(np.abs(p_s - ref.p_s)[away_from(edge_times)]) < 0.5e5


def _simulate_cli(*args):
    import subprocess

    from hydraulic_axis.testing import executable
    return subprocess.run([executable('hydraulic-axis'), 'simulate', *args],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_simulate_axes_as_documented_shows_the_shared_pump(tmp_path):
    """``hydraulic-axis simulate --axes config/axes_lab_rig.yaml`` (README): the table says
    each axis moved slower together than alone, the CSV holds both, the figure is written."""
    import csv

    from helpers import check_png_figure
    from hydraulic_axis.paths import config_dir

    out = tmp_path / 'sim'
    result = _simulate_cli('--axes', str(config_dir() / 'axes_lab_rig.yaml'), '--duration', '4',
                           '--out', str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    rows = [line.split() for line in result.stdout.splitlines()
            if line.startswith(('axis_1', 'axis_2'))]
    assert len(rows) == 2, result.stdout
    for row in rows:
        assert row[-1].endswith('x') and float(row[-1][:-1]) > 1.2, result.stdout
    with open(out / 'axes.csv') as f:
        data = list(csv.reader(f))
    head = data[0]
    for name in ('p_s [Pa]', 'q_drawn [m^3/s]', 'axis_1.x [m]', 'axis_2.x_alone [m]',
                 'axis_2.p_s_alone [Pa]'):
        assert name in head, head
    assert len(data) == 4002
    check_png_figure(out / 'axes.png', size=(1100, 1100))


@pytest.mark.parametrize('text, expected', [
    ('axes: []\n', 'non-empty list "axes"'),
    ('axes:\n  - {preset: lab_rig, colour: red}\n', 'axes[0]: unknown key(s) colour'),
    ('axes:\n  - {preset: lab_rig}\n  - {params: a.yaml, preset: lab_rig}\n',
     'axes[1]: expected one of preset or params'),
    ('axes:\n  - {preset: no_such}\n', "axes[0]: unknown preset 'no_such'"),
    ('axes:\n  - {preset: lab_rig, set: {load.mass: -1}}\n', 'axes[0]: load.mass'),
    ('axes:\n  - {name: a, preset: lab_rig}\n  - {name: a, preset: lab_rig}\n',
     "axes[1].name: 'a' is used twice"),
    ('axes:\n  - {name: 1x, preset: lab_rig}\n', 'axes[0].name: expected a ROS name token'),
    ('axes:\n  - {preset: lab_rig, program: {on_time: 0}}\n', 'axes[0].program.on_time'),
])
def test_a_bad_axes_file_names_the_entry(tmp_path, text, expected):
    from hydraulic_axis.model.multi_axis import load_axes

    path = tmp_path / 'axes.yaml'
    path.write_text(text)
    with pytest.raises(ParamError) as info:
        load_axes(path)
    assert str(info.value).startswith(f'{path}: ') and expected in str(info.value), info.value
    result = _simulate_cli('--axes', str(path), '--out', str(tmp_path / 'out'))
    assert result.returncode != 0 and 'Traceback' not in result.stderr, result.stderr
    assert expected in result.stderr, result.stderr
    assert not (tmp_path / 'out').exists()


def test_set_params_of_one_axis_keeps_the_others_and_refuses_a_second_line_step():
    lab = load_preset('lab_rig')
    plant = MultiAxisPlant([lab, lab])
    for _ in range(300):
        plant.step([1.0, 0.0])
    heavy = lab.replace(load__mass=3.0 * lab.load.mass)
    before = plant.plants[1].state
    plant.set_params(0, heavy)
    assert plant.plants[0].params.load.mass == heavy.load.mass
    assert np.array_equal(plant.plants[1].state, before)
    plant.step([1.0, 0.0])
    with pytest.raises(ParamError, match='line.time_step'):
        plant.set_params(1, lab.replace(line__time_step=0.5 * lab.line.time_step))
    assert plant.plants[1].params.line.time_step == lab.line.time_step
    assert all(np.isfinite(s.p_s) for s in plant.step([0.0, 0.0]))
