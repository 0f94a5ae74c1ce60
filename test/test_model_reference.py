# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Fixed-step Plant against the stiff solve_ivp reference of the same equations."""

import numpy as np
import pytest

from hydraulic_axis.model import load_preset, simulate
from hydraulic_axis.model.reference import solve_reference
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = [pytest.mark.quick, pytest.mark.slow]   # seconds each: not in make test-quick

BAR = 1e5


def excluded(t, instants, window=0.010):
    mask = np.zeros(len(t), bool)
    for ti in instants:
        mask |= (t >= ti) & (t < ti + window)
    return mask


def compare(params, program, duration):
    trace = simulate(params, program, duration)
    ref = solve_reference(params, program.edges(), duration, trace.t)
    instants = [t for t, _ in program.edges()] + [t for t, _ in ref.end_stop_times]
    keep = ~excluded(trace.t, instants)
    return trace, ref, keep


@pytest.mark.parametrize('mode', ['constant', 'pump'])
def test_paper_experiment_matches_stiff_reference(mode):
    params = load_preset('paper_simulation').replace(supply__mode=mode)
    trace, ref, keep = compare(params, ValveProgram(), 3.0)
    assert np.max(np.abs(trace.x - ref.x)) < 1e-4
    # end stop: the reference event time against the first plant sample at the stop
    assert len(ref.end_stop_times) == 1 and ref.end_stop_times[0][1] == 1
    t_ref = ref.end_stop_times[0][0]
    t_plant = trace.t[np.argmax(trace.end_stop == 1)]
    assert 0.0 <= t_plant - t_ref < 1e-3
    assert np.max(np.abs(trace.p_a - ref.p_a)[keep]) < 0.5 * BAR
    assert np.max(np.abs(trace.p_b - ref.p_b)[keep]) < 0.5 * BAR
    if params.supply.mode == 'pump':
        assert np.max(np.abs(trace.p_s - ref.p_s)[keep]) < 0.5 * BAR
    assert ref.slip_times and 1.0 <= ref.slip_times[0] < 1.001


def test_stick_slip_and_retraction_match_reference():
    # extend 0.3 s, stop mid-stroke by stiction, then retract to the lower stop; spool lag on
    params = load_preset().replace(valve__model='lag', valve__time_constant=5e-3,
                                   initial__position=0.02)
    program = ValveProgram(start_delay=0.1, on_time=0.3, pause=0.2, repetitions=2,
                           direction='alternate')
    trace, ref, keep = compare(params, program, 1.5)
    assert ref.stick_times, 'the piston should come to rest by stiction between the pulses'
    assert [s for _, s in ref.end_stop_times] == [-1]
    keep &= ~excluded(trace.t, ref.stick_times + ref.slip_times)
    assert np.max(np.abs(trace.x - ref.x)) < 1e-4
    assert np.max(np.abs(trace.spool - ref.spool)) < 1e-6
    assert np.max(np.abs(trace.p_a - ref.p_a)[keep]) < 0.5 * BAR
    assert np.max(np.abs(trace.p_b - ref.p_b)[keep]) < 0.5 * BAR


def test_entrained_air_model_matches_reference():
    # up to 2.05 s: opening, breakaway, motion, end stop and the closing at 2.0 s, where the air
    # acts (low chamber pressures); the closed, standing last second is the other tests' (and
    # cost this solve_ivp two fifths of its time)
    params = load_preset().replace(fluid__air_fraction=0.01)
    trace, ref, keep = compare(params, ValveProgram(), 2.05)
    assert np.max(np.abs(trace.x - ref.x)) < 1e-4
    assert np.max(np.abs(trace.p_a - ref.p_a)[keep]) < 0.5 * BAR
    assert np.max(np.abs(trace.p_b - ref.p_b)[keep]) < 0.5 * BAR
    # softer oil at low pressure: the breakaway takes longer than with constant E'
    stiff = simulate(load_preset(), ValveProgram(), 1.1)
    assert np.argmax(trace.x > 1e-4) > np.argmax(stiff.x > 1e-4)
