# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Oil conservation of the transmission lines and the floor of every line node.

The oil balance (plant.OilBalance, kept by the kernel): per side, the oil that came in through
the valve port equals the oil the line holds (its cavities taken off) plus the oil its chamber
took in. Cavities that collapse must give their volume back to the liquid (the discrete vapour
cavity model with the collapse closed exactly), which an oil gain of the order of the cavities
(issue 19: +0.5 ... +0.9 cm^3 on 1.6 cm^3 of cavity) would show.
"""

import numpy as np
import pytest

from hydraulic_axis.model import kernel as k, list_presets, load_preset, Plant, simulate
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

PAPER = load_preset('paper_simulation')
# the sealed transient of issue 19: 200 kg extending, valve shut at 0.35 s during the motion;
# line A cavitates at its valve end while the piston runs on, the cavity collapses again
SEALED = PAPER.replace(load__mass=200.0, line__model='transmission')
P_CAV = PAPER.fluid.cavitation_pressure


def sealed_command(t):
    return 1.0 if 0.05 <= t < 0.35 else 0.0


def worst(trace):
    """(largest |balance|, largest |balance - coupling|, largest cavity) over both sides."""
    o = trace.oil
    bal = max(np.max(np.abs(o.balance_a)), np.max(np.abs(o.balance_b)))
    line = max(np.max(np.abs(o.balance_a - o.coupling_a)),
               np.max(np.abs(o.balance_b - o.coupling_b)))
    return bal, line, max(np.max(o.cavity_a), np.max(o.cavity_b))


# line steps of 250, 50 and 10 us: 5, 27 and 139 reaches per 2 m line (issue 19's grids).
# The issue asks |balance| <= 1e-3 of the largest cavity. Measured: <= 1e-11 on every grid
# (rounding), since the chamber takes in exactly the trapezoid of the line's end flow over each
# line step (kernel._chamber_take); before that the RK4 substeps' own integral of that flow
# left 1.4e-3 (steady) / 2.6e-3 (side B's own cavity) on the 250 us grid.
@pytest.mark.parametrize('friction', ['steady', 'unsteady'])
@pytest.mark.parametrize('time_step, reaches, bound', [(2.5e-4, 5, 1e-3), (5e-5, 27, 1e-3),
                                                       (1e-5, 139, 1e-3)])
def test_sealed_transient_with_cavities_conserves_oil(friction, time_step, reaches, bound):
    params = SEALED.replace(line__friction=friction, line__time_step=time_step)
    assert params.line_grid(1e-3).segments == (reaches, reaches)
    trace = simulate(params, sealed_command, 0.8)
    o = trace.oil
    cav = o.cavity_a
    assert cav.max() > 1e-6                      # > 1 cm^3 of cavity in line A ...
    peak = int(np.argmax(cav))
    assert np.any(cav[peak:] == 0.0)             # ... that collapses again
    bal, line, largest = worst(trace)
    assert line <= 1e-9 * largest               # the line: exact but for rounding
    assert bal <= bound * largest
    # and each side against its own cavity (side B's is the smaller)
    assert np.max(np.abs(o.balance_b)) <= bound * max(np.max(o.cavity_b), 1e-9)
    # sealed after the switch-off: no port flow, so side A's oil only moves between its line
    # and its chamber
    shut = trace.t >= 0.36
    assert np.ptp(o.port_a[shut]) < 1e-12
    assert trace.p_line_min.min() >= P_CAV


def test_lab_rig_flowing_conserves_oil():
    params = load_preset('lab_rig')
    trace = simulate(params, ValveProgram(), 3.0)
    bal, line, largest = worst(trace)
    assert largest > 1e-6
    assert line <= 1e-9 * largest
    assert bal <= 1e-3 * largest
    # the port flows are the oil that moved: the stroke's volume and its compression
    o = trace.oil
    stroke = params.cylinder.stroke * params.cylinder.piston_area
    assert o.port_a[-1] == pytest.approx(stroke, rel=0.05)
    assert -o.port_b[-1] == pytest.approx(params.cylinder.area_ratio * stroke, rel=0.05)


def test_oil_balance_from_the_plant_and_from_its_lines():
    # the stepped Plant keeps the same balance as simulate, and the line oil is what the
    # public line state says (kernel.line_oil recomputed here from plant.lines)
    params = SEALED.replace(line__time_step=5e-5)
    plant = Plant(params)
    for i in range(500):
        plant.step(sealed_command(i * 1e-3))
    ob = plant.oil_balance()
    trace = simulate(params, sealed_command, 0.5)
    assert ob.balance_a == trace.oil.balance_a[-1]
    assert ob.port_a == trace.oil.port_a[-1]
    grid = params.line_grid(1e-3)
    ln = plant.lines
    n = grid.segments[0]
    z = grid.impedance[0]
    r = grid.resistance[0] / n
    bm = z - 0.5 * r
    p, qu, qd, vc = ln[0, k.LP, :n + 1], ln[0, k.LQU, :n + 1], ln[0, k.LQD, :n + 1], ln[0, k.LVC]
    dtl = grid.time_step
    outgoing = np.sum(p[:-1] + bm * qd[:-1]) + np.sum(p[1:] - bm * qu[1:])
    oil = dtl / (2 * z) * outgoing - np.sum(vc) + 0.5 * dtl * qd[n]
    assert ob.line_a == pytest.approx(oil, rel=1e-12, abs=1e-18)
    assert ob.cavity_a == np.sum(vc)


@pytest.mark.parametrize('name', list_presets())
def test_no_node_below_the_floor_in_any_preset_experiment(name):
    params = load_preset(name)
    trace = simulate(params, ValveProgram(), 3.0)
    floor = params.fluid.cavitation_pressure
    assert trace.p_line_min.min() >= floor
    assert min(trace.p_a.min(), trace.p_b.min(), trace.p_a_valve.min(),
               trace.p_b_valve.min()) >= floor
    if params.line.model == 'transmission':
        # the floor is reached (cavitation happens in these experiments), never crossed
        assert trace.p_line_min.min() == floor


def test_return_line_back_pressure_shifts_the_steady_pressures():
    # valve.tank_pressure: B->T drains against p_T, so in steady motion at the pump's flow
    # (lab_rig, lumped lines) p_B rises by p_T and, by the force balance, p_A by alpha * p_T
    rig = load_preset('lab_rig').replace(line__model='lumped')
    base = simulate(rig, ValveProgram(), 1.9)
    back = simulate(rig.replace(valve__tank_pressure=3e5), ValveProgram(), 1.9)
    steady = (base.t > 1.3) & (base.t < 1.9)
    np.testing.assert_allclose(back.p_b[steady] - base.p_b[steady], 3e5, atol=50.0)
    alpha = rig.cylinder.area_ratio
    np.testing.assert_allclose(back.p_a[steady] - base.p_a[steady], alpha * 3e5, atol=50.0)


@pytest.mark.parametrize('line_model', ['lumped', 'transmission'])
def test_tandem_centre_unloads_the_pump(line_model):
    # valve.cv_pt: at the centre the pump's flow goes P->T, so the supply settles at
    # p_T + (Q_pump/c_v,PT)^2 instead of the relief pressure; the solve_ivp reference agrees
    cv = 1.12e-6        # 30 l/min at 2 bar (tandem centre, doc/model.md)
    params = load_preset('lab_rig').replace(valve__cv_pt=cv, valve__tank_pressure=1e5,
                                            line__model=line_model)
    trace = simulate(params, ValveProgram(), 0.9)
    expected = 1e5 + (params.pump_flow / cv) ** 2
    assert trace.p_s[-1] == pytest.approx(expected, rel=1e-6)
    assert expected < 5e5
    if line_model == 'lumped':
        from hydraulic_axis.model.reference import solve_reference
        ref = solve_reference(params.replace(valve__model='ideal', valve__dead_time_on=0.0,
                                             valve__travel_time_on=0.0,
                                             valve__dead_time_off=0.0,
                                             valve__travel_time_off=0.0),
                              [], 0.9, trace.t)
        assert ref.p_s[-1] == pytest.approx(expected, rel=1e-6)


def _ideal_lumped_rig(**changes):
    return load_preset('lab_rig').replace(line__model='lumped', valve__model='ideal',
                                          valve__dead_time_on=0.0, valve__travel_time_on=0.0,
                                          valve__dead_time_off=0.0, valve__travel_time_off=0.0,
                                          **changes)


def test_flow_dependent_back_pressure_and_accumulator_against_the_reference():
    # valve.tank_resistance: p_T = tank_pressure + R*q on each path to tank; in steady motion
    # p_B rises by exactly that at B->T's flow (alpha * A_p * v). supply.accumulator_*: the
    # supply's capacity. Both against solve_ivp (reference.py, written with its own root
    # solve), outside the first 0.1 s after the opening (the events' timing there)
    from hydraulic_axis.model.reference import solve_reference
    base = _ideal_lumped_rig()
    back = _ideal_lumped_rig(valve__tank_pressure=1e5, valve__tank_resistance=4e8,
                             supply__accumulator_volume=1e-4,
                             supply__accumulator_precharge=150e5)
    t0 = simulate(base, ValveProgram(), 1.8)
    t1 = simulate(back, ValveProgram(), 1.8)
    steady = (t0.t > 1.3) & (t0.t < 1.8)
    q_b = back.cylinder.area_ratio * back.cylinder.piston_area * np.median(t1.v[steady])
    shift = 1e5 + 4e8 * q_b
    assert shift > 1.5e5
    np.testing.assert_allclose(t1.p_b[steady] - t0.p_b[steady], shift, atol=100.0)
    ref = solve_reference(back, [(1.0, 1.0)], 1.8, t1.t)
    outside = (t1.t < 1.0) | (t1.t > 1.1)
    assert np.max(np.abs(t1.p_b - ref.p_b)[outside]) < 10.0
    assert np.max(np.abs(t1.p_a - ref.p_a)[outside]) < 10.0
    assert np.max(np.abs(t1.p_s - ref.p_s)[outside]) < 1e4
    # the accumulator's oil (precharge 150 bar, relief ~215 bar) drives the opening
    opening = (t0.t > 1.0) & (t0.t < 1.3)
    assert t1.p_a[opening].max() > 1.3 * t0.p_a[opening].max()


@pytest.mark.parametrize('friction', ['steady', 'unsteady'])
def test_chamber_intake_is_the_oil_its_state_holds(friction):
    # the chamber's port integral (OilBalance.chamber_a, which carries kernel._chamber_take's
    # correction) checked against the chamber's own state: while the piston sticks (x fixed,
    # constant E', no leakage) its oil changes by V/E' dp + d(void), whatever the line does
    params = SEALED.replace(line__friction=friction, line__time_step=2.5e-4)
    trace = simulate(params, sealed_command, 0.8)
    stuck = np.nonzero((trace.v == 0.0) & (trace.t > 0.36))[0]
    a, b = stuck[0], stuck[-1]
    assert b - a > 200 and np.all(trace.x[a:b + 1] == trace.x[a])
    assert np.ptp(trace.p_a[a:b + 1]) > 1e5          # the line rings against it meanwhile
    v_end, _ = params._end_volumes(params.line_grid(1e-3))
    volume = v_end + params.cylinder.piston_area * trace.x[a]
    held = (volume / params.fluid.bulk_modulus * (trace.p_a[b] - trace.p_a[a])
            + trace.void_a[b] - trace.void_a[a])
    taken = trace.oil.chamber_a[b] - trace.oil.chamber_a[a]
    assert abs(taken - held) <= 1e-9 * trace.oil.cavity_a.max()
