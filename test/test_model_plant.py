# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Model physics against hand calculations: orifice law, steady motion, stiction, end stops,
leakage, pump + relief, spool lag, and the Plant API."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hydraulic_axis.model import kernel as k, load_preset, Plant, Sample, simulate
from hydraulic_axis.model.operating_point import BAR, derive, LPM
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

RIG = load_preset('paper_simulation')


def run_plant(params, u, duration, dt=1e-3):
    plant = Plant(params, dt)
    samples = [plant.step(u(plant.t) if callable(u) else u)
               for _ in range(int(round(duration / dt)))]
    return plant, samples


@pytest.mark.parametrize('p_tr', [1e3, 5e4, 1e6])
def test_orifice_law_is_sqrt_above_transition_and_c1_at_it(p_tr):
    for dp in (p_tr, 2 * p_tr, 210e5, -3 * p_tr):
        assert math.isclose(k.orifice(dp, p_tr), math.copysign(math.sqrt(abs(dp)), dp))
    eps = p_tr * 1e-7
    below, above = k.orifice(p_tr - eps, p_tr), k.orifice(p_tr + eps, p_tr)
    assert math.isclose(below, above, rel_tol=1e-6)
    slope_below = (k.orifice(p_tr - eps, p_tr) - k.orifice(p_tr - 2 * eps, p_tr)) / eps
    slope_above = (k.orifice(p_tr + 2 * eps, p_tr) - k.orifice(p_tr + eps, p_tr)) / eps
    assert math.isclose(slope_below, 0.5 / math.sqrt(p_tr), rel_tol=1e-4)
    assert math.isclose(slope_above, 0.5 / math.sqrt(p_tr), rel_tol=1e-4)
    assert k.orifice(0.0, p_tr) == 0.0
    assert k.orifice(-p_tr / 2, p_tr) == -k.orifice(p_tr / 2, p_tr)


def test_steady_extension_matches_hand_calculation():
    op = derive()
    _, samples = run_plant(RIG, 1.0, 0.5)
    s = samples[-1]
    assert s.end_stop == 0
    assert s.v == pytest.approx(op.velocity, rel=1e-4)
    assert s.q_a == pytest.approx(op.q_a, rel=1e-4)
    assert s.q_b == pytest.approx(op.q_b, rel=1e-4)
    assert s.p_b == pytest.approx(op.p_b, rel=1e-3)
    assert s.p_a == pytest.approx(op.p_a, rel=1e-3)
    assert s.force == pytest.approx(op.friction, rel=1e-3)   # force balance (10)


def test_steady_extension_other_parameters_hand_calculation():
    # smaller supply, heavier friction, an external load: solve equations (2), (3), (10), (11)
    # for the steady state by hand (scalar root in v) and compare
    prm = RIG.replace(supply__pressure=100e5, friction__coulomb=400.0, load__force=300.0)
    a, al = prm.cylinder.piston_area, prm.cylinder.area_ratio
    c1, c4 = prm.valve.cv_pa, prm.valve.cv_bt
    f = prm.friction

    def residual(v):
        p_a = prm.supply.pressure - (a * v / c1) ** 2
        p_b = (al * a * v / c4) ** 2
        ff = f.viscous * v + f.coulomb + f.stribeck * math.exp(-v / f.stribeck_velocity)
        return a * (p_a - al * p_b) - prm.load.force - ff
    v = brentq(residual, 1e-6, 1.0)
    _, samples = run_plant(prm, 1.0, 0.4)
    s = samples[-1]
    assert s.v == pytest.approx(v, rel=1e-4)
    assert s.p_a == pytest.approx(prm.supply.pressure - (a * v / c1) ** 2, rel=1e-3)
    assert s.p_b == pytest.approx((al * a * v / c4) ** 2, rel=1e-3)


def test_stiction_holds_below_breakaway_and_releases_above():
    # valve open, supply so low that p_S*A_p = 625 N < 800 N breakaway: no motion at all
    held = RIG.replace(supply__pressure=5e5, valve__transition_pressure=1e4)
    _, samples = run_plant(held, 1.0, 0.3)
    assert all(s.x == 0.0 and s.v == 0.0 for s in samples)
    assert samples[-1].p_a == pytest.approx(5e5, rel=1e-3)
    assert samples[-1].end_stop == -1
    # 7 bar: 875 N > 800 N, the piston breaks away (and, with the Stribeck drop from 800 N to
    # ~200 N, moves in stick-slip: it has moved, and it has been at rest again in between)
    free = RIG.replace(supply__pressure=7e5, valve__transition_pressure=1e4)
    _, samples = run_plant(free, 1.0, 0.3)
    assert samples[-1].x > 1e-3
    assert any(s.v == 0.0 and s.x > 0.0 for s in samples)


def test_external_force_below_breakaway_holds_mid_stroke_without_chatter():
    # extend, close the valve mid-stroke: the piston must stop and stay stopped exactly
    prm = RIG.replace(initial__position=0.0)
    program = ValveProgram(start_delay=0.01, on_time=0.3, pause=1.0)
    trace = simulate(prm, program, 1.0)
    after = trace.t > 0.4
    assert np.all(trace.v[after] == 0.0)
    assert np.ptp(trace.x[after]) == 0.0
    assert 0.0 < trace.x[-1] < prm.cylinder.stroke
    # the stop is a stick (not an end stop) and the pressures it holds are below breakaway
    assert np.all(trace.end_stop[after] == 0)
    assert np.all(np.abs(trace.force[after] - prm.load.force) <= prm.breakaway_force)
    # no chattering: velocity changes sign at most a few times while the piston comes to rest
    v = trace.v[(trace.t > 0.31) & (trace.t < 0.4)]
    signs = np.sign(v[v != 0.0])
    assert np.count_nonzero(np.diff(signs)) <= 4


def test_end_stops_clamp_reset_velocity_and_release():
    prm = RIG.replace(initial__position=0.1)
    plant = Plant(prm)
    samples = [plant.step(-1.0) for _ in range(1000)]
    hit = next(i for i, s in enumerate(samples) if s.end_stop == -1)
    assert all(s.x == 0.0 and s.v == 0.0 and s.end_stop == -1 for s in samples[hit:])
    assert min(s.x for s in samples) == 0.0
    last = samples[-1]
    assert last.p_b == pytest.approx(prm.supply.pressure, rel=1e-4)
    assert abs(last.p_a) < 1e3
    # force points away from the stop (extend): the piston leaves it
    samples = [plant.step(1.0) for _ in range(100)]
    assert samples[-1].end_stop == 0 and samples[-1].x > 0.005
    # extended stop: position clamped to the stroke
    samples = [plant.step(1.0) for _ in range(1500)]
    assert samples[-1].end_stop == 1 and samples[-1].x == prm.cylinder.stroke
    assert max(s.x for s in samples) == prm.cylinder.stroke
    assert samples[-1].p_a == pytest.approx(prm.supply.pressure, rel=1e-4)


def test_internal_leakage_steady_state_at_end_stop():
    c_li = 1e-11
    prm = RIG.replace(leakage__internal=c_li)
    _, samples = run_plant(prm, 1.0, 1.5)
    s = samples[-1]
    assert s.end_stop == 1
    c1, c4, p_s = prm.valve.cv_pa, prm.valve.cv_bt, prm.supply.pressure

    # A: c1*sqrt(p_S - p_A) = C_Li*(p_A - p_B); B: C_Li*(p_A - p_B) = c4*sqrt(p_B)
    def residual(p_a):
        q = c1 * math.sqrt(p_s - p_a)
        p_b = (q / c4) ** 2
        return q - c_li * (p_a - p_b)
    p_a = brentq(residual, 0.5 * p_s, p_s)
    q = c_li * (p_a - (c1 * math.sqrt(p_s - p_a) / c4) ** 2)
    assert s.p_a == pytest.approx(p_a, rel=1e-6)
    assert s.q_a == pytest.approx(q, rel=1e-3)
    assert s.q_b == pytest.approx(q, rel=1e-3)
    assert s.p_b == pytest.approx((q / c4) ** 2, rel=1e-3)


def test_external_leakage_steady_state():
    c_le = 1e-11
    prm = RIG.replace(leakage__external_a=c_le)
    _, samples = run_plant(prm, 1.0, 1.5)
    s = samples[-1]
    c1, p_s = prm.valve.cv_pa, prm.supply.pressure
    p_a = brentq(lambda p: c1 * math.sqrt(p_s - p) - c_le * p, 0.5 * p_s, p_s)
    assert s.p_a == pytest.approx(p_a, rel=1e-6)
    assert s.q_a == pytest.approx(c_le * p_a, rel=1e-3)


def test_pump_mode_reaches_relief_pressure_with_valve_closed():
    prm = load_preset('paper_simulation').replace(supply__mode='pump')
    _, samples = run_plant(prm, 0.0, 0.2)
    s = samples[-1]
    # whole pump flow through the relief: Q = g*(d - w/2), g = Q/override, w = 0.1*override
    expected = prm.supply.relief_pressure + 1.05 * prm.supply.relief_override
    assert s.p_s == pytest.approx(expected, rel=1e-6)
    assert s.x == 0.0 and s.p_a == 0.0
    # pump started at 0 Pa: rises monotonically
    ps = np.array([x.p_s for x in samples])
    assert ps[0] > 0 and np.all(np.diff(ps) >= -1e-6)


def test_pump_mode_motion_uses_pump_delivery():
    prm = load_preset('paper_simulation').replace(supply__mode='pump')
    trace = simulate(prm, ValveProgram(), 3.0)
    steady = (trace.t > 1.2) & (trace.t < 1.8)
    q_pump = prm.pump_flow
    # the valve needs 15.9 l/min at 210 bar, the pump gives 15.77: relief shut, all pump flow
    assert np.allclose(trace.q_a[steady], q_pump, rtol=1e-4)
    assert np.allclose(trace.v[steady], q_pump / prm.cylinder.piston_area, rtol=1e-4)
    assert np.all(trace.p_s[steady] < prm.supply.relief_pressure)
    assert trace.p_a[-1] == pytest.approx(expected_relief(prm), rel=1e-4)


def expected_relief(prm):
    return prm.supply.relief_pressure + 1.05 * prm.supply.relief_override


@pytest.mark.parametrize('tau', [0.0, 2e-4, 5e-3])
def test_spool_first_order_lag(tau):
    plant = Plant(RIG.replace(valve__model='lag', valve__time_constant=tau))
    for i in range(1, 6):
        s = plant.step(1.0)
        expected = 1.0 if tau == 0 else 1.0 - math.exp(-i * 1e-3 / tau)
        assert s.spool == pytest.approx(expected, rel=1e-12)


def test_plant_api_time_clamp_reset_set_params():
    plant = Plant(RIG, dt=1e-3)
    for i in range(1, 2001):
        s = plant.step(5.0 if i < 1500 else -7.0)
    assert isinstance(s, Sample) and s.t == 2.0 and plant.t == 2.0
    assert s.u == -1.0
    x_before = plant.state[k.X]
    plant.set_params(RIG.replace(friction__coulomb=300.0))
    assert plant.state[k.X] == x_before and plant.params.friction.coulomb == 300.0
    plant.reset()
    assert plant.t == 0.0 and plant.state[k.X] == 0.0
    s = plant.step(0.0)
    assert s.t == 1e-3 and s.p_a == 0.0 and s.p_s == RIG.supply.pressure
    assert s.end_stop == -1
    with pytest.raises(ValueError):
        Plant(RIG, dt=0.0)
    before = plant.state
    with pytest.raises(ValueError, match='finite'):
        plant.step(float('nan'))
    np.testing.assert_array_equal(plant.state, before)


@pytest.mark.parametrize('dt', [1e-4, 5e-4, 2e-3])
def test_other_output_steps_agree(dt):
    coarse = simulate(RIG, ValveProgram(), 2.5, dt=dt)
    fine = simulate(RIG, ValveProgram(), 2.5)
    idx = np.round(coarse.t / 1e-3).astype(int)
    np.testing.assert_allclose(coarse.x, fine.x[idx], atol=2e-4)
    assert coarse.p_a[-1] == pytest.approx(fine.p_a[-1], rel=1e-6)


def test_simulate_matches_step_by_step_plant():
    program = ValveProgram()
    trace = simulate(RIG, program, 2.5)
    plant = Plant(RIG)
    xs, pas = [0.0], [0.0]
    for ti in trace.t[:-1]:
        s = plant.step(program(ti))
        xs.append(s.x)
        pas.append(s.p_a)
    np.testing.assert_allclose(trace.x, xs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(trace.p_a, pas, rtol=0, atol=1e-3)
    assert trace.t[1000] == 1.0 and trace.u[1000] == 1.0 and trace.u[999] == 0.0


@pytest.mark.parametrize('preset, changes', [
    ('lab_rig', {}),
    ('lab_rig_proportional', {}),
    ('paper_simulation', {'line__model': 'transmission', 'sensor__location': 'valve',
                          'valve__model': 'lag', 'valve__time_constant': 0.005}),
    ('paper_simulation', {'sensor__model': 'second_order', 'valve__model': 'lag',
                          'valve__time_constant': 0.005}),
])
def test_every_sample_field_of_step_equals_simulate(preset, changes):
    """The compiled row behind Plant.step/sample (kernel.sample_row) against simulate's arrays:
    every Sample field bit for bit, with its type, over the opening and the end stop (a
    continuous spool; u of a step's Sample is the command held over the step just ended)."""
    params = load_preset(preset).replace(**changes)
    program = ValveProgram()
    trace = simulate(params, program, 2.2)
    plant = Plant(params)
    samples = [plant.sample()] + [plant.step(program(ti)) for ti in trace.t[:-1]]
    assert len(Sample._fields) == k.N_ROW
    for i, name in enumerate(Sample._fields):
        got = np.array([sample[i] for sample in samples])
        want = getattr(trace, name) if name != 'u' else np.r_[0.0, trace.u[:-1]]
        np.testing.assert_array_equal(got, want, err_msg=name)
    assert all(type(sample.end_stop) is int and type(sample.x) is float for sample in samples)
    assert {0, 1} <= {sample.end_stop for sample in samples}
    assert plant.sample() == samples[-1]


def test_trace_csv(tmp_path):
    trace = simulate(RIG, ValveProgram(), 0.01)
    trace.write_csv(tmp_path / 'trace.csv')
    lines = (tmp_path / 'trace.csv').read_text().splitlines()
    assert lines[0] == ('t [s],valve [-],x [m],v [m/s],p_a [Pa],p_b [Pa],q_a [m^3/s],'
                        'q_b [m^3/s]')
    assert len(lines) == 12
    pump = simulate(load_preset('paper_simulation').replace(supply__mode='pump'), ValveProgram(),
                    0.01)
    pump.write_csv(tmp_path / 'pump.csv')
    head, first = (tmp_path / 'pump.csv').read_text().splitlines()[:2]
    assert head.endswith(',p_s [Pa]') and first.split(',')[0] == '0.000000'


def test_paper_experiment_reproduction():
    trace = simulate(RIG, ValveProgram(), 3.0)
    steady = (trace.t > 1.2) & (trace.t < 1.9)
    assert np.median(trace.q_a[steady]) / LPM == pytest.approx(15.9, abs=0.05)
    assert np.median(trace.q_b[steady]) / LPM == pytest.approx(9.9, abs=0.1)
    assert np.median(trace.v[steady]) == pytest.approx(0.212, abs=0.002)
    assert np.median(trace.p_b[steady]) / BAR == pytest.approx(6.5, abs=0.05)
    assert np.median(trace.p_a[steady]) / BAR == pytest.approx(6.04, abs=0.05)   # paper: 4
    t_end = trace.t[np.argmax(trace.end_stop == 1)]
    assert 1.93 < t_end < 1.96
    assert trace.p_a[1999] / BAR == pytest.approx(210, abs=0.5)
    assert abs(trace.p_b[1999]) / BAR < 0.05
    early = (trace.t > 1.0) & (trace.t < 1.05)
    assert trace.p_a[early].max() > 1.2 * np.median(trace.p_a[steady])   # breakaway peak


def test_entrained_air_bulk_modulus_hand_values():
    prm = RIG.replace(fluid__air_fraction=0.01)
    p = prm.to_array()
    e = prm.fluid.bulk_modulus
    assert k.bulk_modulus(1e5, RIG.to_array()) == e
    for p_gauge in (0.0, 5e5, 210e5):
        p_abs = p_gauge + 1e5
        r = 0.01 / 0.99 * (1e5 / p_abs) ** (1 / 1.4)
        expected = (1 + r) / (1 / e + r / (1.4 * p_abs))
        assert k.bulk_modulus(p_gauge, p) == pytest.approx(expected, rel=1e-12)
    assert k.bulk_modulus(0.0, p) < 0.02 * e          # 1 % air at 1 bar: very soft
    assert k.bulk_modulus(210e5, p) > 0.9 * e         # at 210 bar close to E'
