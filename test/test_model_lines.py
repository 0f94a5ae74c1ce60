# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Transmission lines against analytic results, the lumped limit against the solve_ivp
reference, mass-conserving cavitation and the valve edge overlaps.

Tolerances: the MOC grid moves the wave speed c to c' so that the line fits a whole number of
reaches (Params.line_grid, at most 2 %, here 0.33 % at the 10 us step); every wave check
allows exactly that shift plus what the sampling can resolve, and says so.
"""

import math

import numpy as np
import pytest

from hydraulic_axis.model import kernel as k
from hydraulic_axis.model import load_preset, Plant, simulate
from hydraulic_axis.model.reference import solve_reference
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

BAR = 1e5
DT = 1e-5                          # 10 us plant step: one line step, 139 reaches of 14 mm
RIG = load_preset()
LINES = RIG.replace(line__model='transmission')
# piston held: breakaway 200 kN against at most 26 kN of hydraulic force
LOCKED = LINES.replace(friction__coulomb=1e5, friction__stribeck=1e5)
C0 = math.sqrt(LINES.line.bulk_modulus / LINES.fluid.density)     # 1438 m/s
LENGTH = LINES.line.length_a
AREA = 0.25 * math.pi * LINES.line.diameter_a ** 2


def speed_shift(params, dt):
    """Relative change of the wave speed by the grid, c'/c - 1."""
    return params.line_grid(dt).speed[0] / C0 - 1.0


def test_wave_travel_time_is_length_over_speed():
    # valve opens at t = 0 against the locked piston: the front reaches the chamber after L/c
    trace = simulate(LOCKED, lambda t: 1.0, 0.004, dt=DT)
    assert trace.p_a_valve[0] > 40 * BAR            # the front leaves the port at once
    arrival = trace.t[np.argmax(trace.p_a > 1 * BAR)]
    travel = LENGTH / C0                             # 1.390 ms
    # grid: c' (0.33 % slower) plus one sample, the front being located to a sample
    bound = abs(LENGTH / (C0 * (1 + speed_shift(LOCKED, DT))) - travel) + DT
    assert abs(arrival - travel) <= bound, (arrival, travel, bound)
    assert np.all(np.abs(trace.p_a[trace.t < travel - bound]) < 1e3)


def test_joukowsky_surge_at_sudden_closure():
    # steady extension, then the valve closes within one step (10 us << 2L/c = 2.8 ms): port B
    # (flow towards the valve) jumps by rho*c*dv, and holds until the reflection returns
    t_close = 0.3
    trace = simulate(LINES, lambda t: 1.0 if t < t_close - 1e-9 else 0.0, t_close + 0.004,
                     dt=DT)
    i = int(round(t_close / DT))
    q = trace.q_b[i - 1]
    assert q > 1.5e-4                                # 9.9 l/min out of line B
    surge = LINES.fluid.density * C0 * (q / AREA)    # rho*c*dv = 40.9 bar
    jump = trace.p_b_valve[i] - trace.p_b_valve[i - 1]
    # exact in the MOC but for c' (impedance rho*c'/A) and one reach of friction (0.02 %)
    assert jump / surge - 1.0 == pytest.approx(speed_shift(LINES, DT), abs=1e-3)
    # the plateau holds for 2L/c (friction and unsteady friction pack the line: it rises,
    # never falls), then the relief wave from the chamber end arrives
    two_way = 2 * LENGTH / C0
    during = (trace.t >= t_close) & (trace.t < t_close + two_way - 2 * DT)
    assert np.all(trace.p_b_valve[during] - trace.p_b_valve[i - 1] >= 0.99 * jump)
    after = (trace.t > t_close + two_way + 3 * DT) & (trace.t < t_close + two_way + 0.0002)
    assert np.all(trace.p_b_valve[after] < trace.p_b_valve[i - 1] + 0.5 * jump)


def quarter_wave(friction):
    # large valve edge: port A is held at the supply pressure; chamber end closed (locked
    # piston, 0.01 cm^3 dead volume = 0.2 mm of line): p_a rings at c/4L about p_S
    prm = LOCKED.replace(valve__cv_pa=1e-5, valve__transition_pressure=1e3,
                         cylinder__dead_volume_a=1e-8, line__friction=friction)
    trace = simulate(prm, lambda t: 1.0, 0.1, dt=DT)
    x = trace.p_a - prm.supply.pressure
    i = np.nonzero(np.diff(np.sign(x)) != 0)[0][:21]
    crossings = trace.t[i] - x[i] * DT / (x[i + 1] - x[i])
    return 0.5 / np.mean(np.diff(crossings)), trace


def test_quarter_wave_resonance_of_line_closed_at_one_end():
    f, trace = quarter_wave('steady')
    f_analytic = C0 / (4 * LENGTH)                   # 179.8 Hz
    # laminar damping shifts the frequency by (R/2I)^2/(2 omega^2) ~ 5e-5; the dead volume
    # lengthens the line by 0.01 %; the crossings are interpolated to << 0.1 % of a period
    assert f / f_analytic - 1.0 == pytest.approx(speed_shift(LINES, DT), abs=1e-3)
    assert trace.p_a.max() > 1.8 * LOCKED.supply.pressure    # the closed end doubles the front


def test_unsteady_friction_lowers_and_damps_the_resonance_as_womersley_theory_says():
    f_steady, steady = quarter_wave('steady')
    f, trace = quarter_wave('unsteady')
    nu = LINES.fluid.viscosity / LINES.fluid.density
    womersley = 0.5 * LINES.line.diameter_a * math.sqrt(2 * math.pi * f_steady / nu)  # ~20
    expected = 1.0 / (math.sqrt(2.0) * womersley)    # first order in 1/alpha: 3.6 %
    # 25 %: second-order terms (~1/alpha^2, 7 % of the shift); measured -3.66 % (Trikha's 3
    # exponentials: -3.0 %)
    assert 1.0 - f / f_steady == pytest.approx(expected, rel=0.25)
    late = trace.t > 0.08
    amp = np.max(np.abs(trace.p_a - LINES.supply.pressure)[late])
    amp_steady = np.max(np.abs(steady.p_a - LINES.supply.pressure)[late])
    assert amp < 0.2 * amp_steady


@pytest.mark.parametrize('dt', [1e-3, 1e-4])
def test_steady_laminar_drop_along_the_lines(dt):
    trace = simulate(LINES, ValveProgram(), 1.9, dt=dt)
    steady = (trace.t > 1.2) & (trace.t < 1.9)
    r = 128 * LINES.fluid.viscosity * LENGTH / (math.pi * LINES.line.diameter_a ** 4)
    drop_a = trace.p_a_valve[steady] - trace.p_a[steady]
    drop_b = trace.p_b[steady] - trace.p_b_valve[steady]
    # trapezoidal friction along the characteristics is exact in steady flow; the motion is
    # steady to 1e-6 here
    np.testing.assert_allclose(drop_a, r * trace.q_a[steady], rtol=1e-6)
    np.testing.assert_allclose(drop_b, r * trace.q_b[steady], rtol=1e-6)
    assert np.median(drop_a) / BAR == pytest.approx(2.09, abs=0.01)     # issue 8: ~2.1 bar
    assert np.median(drop_b) / BAR == pytest.approx(1.31, abs=0.01)     # ~1.3 bar


@pytest.mark.slow
def test_short_line_is_the_lumped_limit_of_the_solve_ivp_reference():
    # the paper's line volume in a 0.1 m long line (35.8 mm bore): 70 us wave delay, 27 Pa of
    # laminar loss; against the lumped model's stiff reference
    d = math.sqrt(RIG.line_volumes()[0] / (0.25 * math.pi * 0.1))
    short = LINES.replace(line__length_a=0.1, line__length_b=0.1, line__diameter_a=d,
                          line__diameter_b=d)
    lumped = short.replace(line__model='lumped')
    assert lumped.chamber_volumes(0.0) == pytest.approx(RIG.chamber_volumes(0.0))
    program = ValveProgram()
    trace = simulate(short, program, 3.0)
    ref = solve_reference(lumped, program.edges(), 3.0, trace.t)
    assert np.max(np.abs(trace.x - ref.x)) < 5e-5
    t_ref = ref.end_stop_times[0][0]
    assert 0.0 <= trace.t[np.argmax(trace.end_stop == 1)] - t_ref < 1e-3
    # the breakaway ringing (Stribeck anti-damping, 625 Hz) is started in the first ms, where
    # two 70 us round trips of the wave differ from a lumped volume; excluded until it decays
    keep = np.ones(len(trace.t), bool)
    for ti in [t for t, _ in program.edges()] + [t_ref]:
        keep &= ~((trace.t >= ti) & (trace.t < ti + 0.025))
    assert np.max(np.abs(trace.p_a - ref.p_a)[keep]) < 0.5 * BAR
    assert np.max(np.abs(trace.p_b - ref.p_b)[keep]) < 0.5 * BAR
    steady = (trace.t > 1.2) & (trace.t < 1.9)
    assert np.max(np.abs(trace.p_a - ref.p_a)[steady]) < 0.01 * BAR


def test_coarse_1ms_grid_agrees_with_fine_grid_where_it_can():
    # at 1 ms the lines have 5 reaches and 250 us line steps (c +1.2 %); at 0.1 ms 27 reaches
    coarse = simulate(LINES, ValveProgram(), 3.0)
    fine = simulate(LINES, ValveProgram(), 3.0, dt=1e-4)
    idx = np.round(coarse.t / 1e-4).astype(int)
    assert np.max(np.abs(coarse.x - fine.x[idx])) < 1e-4
    steady = (coarse.t > 1.2) & (coarse.t < 1.9)
    for name in ('p_a', 'p_b', 'p_a_valve', 'p_b_valve'):
        a, b = getattr(coarse, name)[steady], getattr(fine, name)[idx][steady]
        assert np.max(np.abs(a - b)) < 0.01 * BAR, name
    t_c = coarse.t[np.argmax(coarse.end_stop == 1)]
    t_f = fine.t[np.argmax(fine.end_stop == 1)]
    assert abs(t_c - t_f) <= 1e-3


def oil_in_chamber_a(trace, params, i):
    """Oil volume [m^3] in chamber A (lumped) at row i: compressed volume minus void."""
    vol = params.chamber_volumes(trace.x[i])[0]
    e = params.fluid.bulk_modulus
    return vol - trace.void_a[i] + vol * trace.p_a[i] / e


def test_chamber_cavitation_keeps_the_oil_and_refills_before_the_pressure_rises():
    # closed valve, piston pushed out by a load: chamber A (trapped) cavitates; the void grows
    # with the piston's displacement and must be refilled before p_a rises again
    prm = RIG.replace(load__force=-300.0, initial__position=0.05, friction__stribeck=0.0,
                      friction__coulomb=10.0)
    plant = Plant(prm, dt=DT)
    samples = [plant.step(0.0) for _ in range(4000)]
    s = samples[-1]
    assert s.p_a == prm.fluid.cavitation_pressure
    assert s.void_a > 0.0 and s.void_b == 0.0
    # A's oil stays what it was (no flow in or out): void = dV - compression at the floor
    # (dp = -E' dV/V down to the floor at V_f = V_0 exp(-p_cav/E'), then void = V - V_f)
    vol0 = prm.chamber_volumes(0.05)[0]
    vol = prm.chamber_volumes(s.x)[0]
    e = prm.fluid.bulk_modulus
    expected = vol - vol0 * math.exp(-prm.fluid.cavitation_pressure / e)
    assert s.void_a == pytest.approx(expected, rel=1e-4)    # RK4 error at the floor crossing
    # now feed A: the pressure stays at the floor until the void is refilled
    trace = []
    for _ in range(300):
        s = plant.step(1.0)
        trace.append(s)
        if s.void_a == 0.0 and s.p_a > 1 * BAR:
            break
    floor = [x for x in trace if x.void_a > 0.0]
    assert floor and all(x.p_a == prm.fluid.cavitation_pressure for x in floor)
    assert trace[-1].void_a == 0.0 and trace[-1].p_a > 1 * BAR


@pytest.mark.slow
def test_lumped_cavitation_matches_reference_with_voids():
    prm = RIG.replace(load__force=-300.0, initial__position=0.05, friction__stribeck=0.0,
                      friction__coulomb=10.0)
    program = ValveProgram(start_delay=0.05, on_time=0.1, pause=1.0)
    trace = simulate(prm, program, 0.3)
    ref = solve_reference(prm, program.edges(), 0.3, trace.t)
    assert trace.void_a.max() > 5e-8
    # 5 % of the largest void: RK4 is first-order accurate across the floor crossing
    np.testing.assert_allclose(trace.void_a, ref.void_a, atol=0.05 * ref.void_a.max())
    assert np.max(np.abs(trace.x - ref.x)) < 1e-5


def test_line_cavitation_conserves_and_collapses():
    # closing the valve during extension: the inflow to line A stops, the piston keeps
    # drawing: the line cavitates at its valve end, the cavity collapses again later
    t_close = 0.3
    plant = Plant(LINES, dt=DT)
    for _ in range(int(round(t_close / DT))):
        plant.step(1.0)
    seen = []
    for _ in range(int(round(0.05 / DT))):
        s = plant.step(0.0)
        seen.append(plant.lines[0, k.LVC].sum())
        assert s.p_a_valve >= LINES.fluid.cavitation_pressure
        assert s.p_a >= LINES.fluid.cavitation_pressure
    assert max(seen) > 0.0
    assert seen[-1] == 0.0


@pytest.mark.parametrize('overlap', [0.0, 0.2, -0.1])
def test_edge_overlap_opening_law(overlap):
    prm = RIG.replace(valve__overlap_pa=overlap, valve__overlap_at=overlap,
                      valve__overlap_pb=overlap, valve__overlap_bt=overlap)
    p = prm.to_array()
    for y in np.linspace(-1, 1, 41):
        g1, g2, g3, g4 = k.edge_gains(y, p)
        a = min(max((y - overlap) / (1 - overlap), 0.0), 1.0)
        b = min(max((-y - overlap) / (1 - overlap), 0.0), 1.0)
        assert g1 == pytest.approx(prm.valve.cv_pa * a, abs=1e-20)
        assert g4 == pytest.approx(prm.valve.cv_bt * a, abs=1e-20)
        assert g2 == pytest.approx(prm.valve.cv_at * b, abs=1e-20)
        assert g3 == pytest.approx(prm.valve.cv_pb * b, abs=1e-20)
    # full opening at |y| = 1 whatever the overlap; closed centre for overlap >= 0
    assert k.edge_gains(1.0, p)[0] == prm.valve.cv_pa
    assert (sum(k.edge_gains(0.0, p)) == 0.0) == (overlap >= 0.0)


def test_overlap_delays_the_opening_with_a_lagging_spool():
    base = RIG.replace(valve__model='lag', valve__time_constant=0.01)
    first = {}
    for overlap in (0.0, 0.3):
        prm = base.replace(valve__overlap_pa=overlap, valve__overlap_bt=overlap)
        trace = simulate(prm, ValveProgram(), 1.2)
        first[overlap] = trace.t[np.argmax(trace.q_a > 1e-6)]
    # y(t) = 1 - exp(-t/tau) crosses 0.3 after tau*ln(1/0.7) = 3.6 ms (1 ms samples; the
    # lagging spool is still at 0 in the row of the command edge)
    assert first[0.0] == pytest.approx(1.001, abs=1e-6)
    assert first[0.3] - first[0.0] == pytest.approx(0.01 * math.log(1 / 0.7), abs=1.5e-3)


@pytest.mark.slow
def test_underlap_leaks_at_centre_and_steady_centre_pressures():
    # underlapped (open) centre: with the spool at 0 all four edges pass oil; symmetric edges
    # hold both ports at p_S/2 with the piston held
    prm = LOCKED.replace(line__model='lumped', valve__overlap_pa=-0.1, valve__overlap_at=-0.1,
                         valve__overlap_pb=-0.1, valve__overlap_bt=-0.1,
                         valve__cv_at=RIG.valve.cv_pa, valve__cv_bt=RIG.valve.cv_pa)
    plant = Plant(prm)
    for _ in range(2500):
        s = plant.step(0.0)
    assert s.p_a == pytest.approx(0.5 * prm.supply.pressure, rel=1e-6)
    assert s.p_b == pytest.approx(0.5 * prm.supply.pressure, rel=1e-6)


def test_transmission_plant_steps_match_offline_simulate():
    program = ValveProgram()
    trace = simulate(LINES, program, 2.2)
    plant = Plant(LINES)
    rows = [plant.step(program(t)) for t in trace.t[:-1]]
    np.testing.assert_allclose(trace.x[1:], [r.x for r in rows], rtol=0, atol=1e-12)
    np.testing.assert_allclose(trace.p_a[1:], [r.p_a for r in rows], rtol=0, atol=1e-3)
    # port pressures: a row of simulate shows the port right after a switch at t_k, the
    # Plant's sample right before it; equal wherever the command does not change
    same = trace.u[1:] == trace.u[:-1]
    np.testing.assert_allclose(trace.p_b_valve[1:][same],
                               np.array([r.p_b_valve for r in rows])[same], rtol=0, atol=1e-3)


def test_set_params_keeps_waves_unless_the_grid_changes():
    plant = Plant(LINES)
    for _ in range(300):
        plant.step(1.0)
    before = plant.lines
    plant.set_params(LINES.replace(friction__coulomb=250.0))
    np.testing.assert_array_equal(plant.lines, before)
    s = plant.state
    plant.set_params(LINES.replace(line__length_a=3.0, line__length_b=3.0))
    lines = plant.lines
    assert lines.shape[2] == max(plant.params.line_grid().segments) + 1
    assert np.all(lines[0, k.LP] == s[k.PA]) and np.all(lines[1, k.LP] == s[k.PB])
    assert np.all(lines[:, k.LQU] == 0.0)
    for _ in range(100):
        sample = plant.step(1.0)
    assert math.isfinite(sample.p_a) and s[k.X] < sample.x < LINES.cylinder.stroke


def _rest_state(params, p_a, p_b):
    plant = Plant(params)
    s, ln = plant._s, plant._ln
    s[k.PA], s[k.PB] = p_a, p_b
    s[k.CEND_A], s[k.CEND_B] = p_a, p_b
    s[k.SEN_A], s[k.SEN_B] = p_a, p_b
    ln[0, k.LP, :], ln[1, k.LP, :] = p_a, p_b
    return plant


@pytest.mark.parametrize('p_a, p_b', [(0.0, 0.0), (3 * BAR, 2 * BAR)])
def test_rest_shortcut_of_the_lines_is_exactly_the_full_step(p_a, p_b):
    """Ports shut and the lines at rest: the step the kernel skips is the one it would compute.

    The full path is forced by a spool that moves inside the land overlap (y 0 -> 1e-12, every
    edge still shut, so the same model); both must agree bit for bit, with the pump filling
    the supply volume meanwhile. A disturbance of 1e-12 m^3/s at one node is not skipped."""
    params = load_preset('lab_rig')
    assert min(params.valve.overlap_pa, params.valve.overlap_pb) > 0.0
    fast, full = _rest_state(params, p_a, p_b), _rest_state(params, p_a, p_b)
    n, dt = fast.n_substeps, fast.dt
    for _ in range(30):
        k.advance(fast._s, fast._ln, 0.0, 0.0, fast._p, dt, n)
        k.advance(full._s, full._ln, 0.0, 1e-12, full._p, dt, n)
        full._s[k.SPOOL] = 0.0
        np.testing.assert_array_equal(fast._s, full._s)
        np.testing.assert_array_equal(fast._ln, full._ln)
    assert fast._s[k.PSUP] > 10 * BAR                 # the supply moved; the rest did not
    assert fast._s[k.PA] == p_a and np.all(fast._ln[0, k.LP] == p_a)
    fast._ln[1, k.LQU, 7] = fast._ln[1, k.LQD, 7] = 1e-12
    before = fast._ln.copy()
    k.advance(fast._s, fast._ln, 0.0, 0.0, fast._p, dt, n)
    assert np.count_nonzero(fast._ln[1, k.LP] != before[1, k.LP]) >= 2
