# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""ValveProgram: the PLC program as a function of time."""

import math

import pytest

from hydraulic_axis.errors import UserError
from hydraulic_axis.model.valve_program import ValveProgram

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat


def test_default_is_the_paper_experiment():
    p = ValveProgram()
    assert p(0.0) == 0.0 and p(0.999) == 0.0
    assert p(1.0) == 1.0 and p(1.5) == 1.0 and p(1.999) == 1.0
    assert p(2.0) == 0.0 and p(3.0) == 0.0
    assert p.end_time == 2.0
    assert p.edges() == [(1.0, 1.0), (2.0, 0.0)]


def test_repetitions_pause_and_directions():
    p = ValveProgram(start_delay=0.5, on_time=0.2, pause=0.3, repetitions=3,
                     direction='alternate', amplitude=0.5)
    assert p.end_time == pytest.approx(0.5 + 3 * 0.2 + 2 * 0.3)
    assert [v for _, v in p.edges()] == [0.5, 0.0, -0.5, 0.0, 0.5, 0.0]
    assert p(0.6) == 0.5 and p(0.75) == 0.0 and p(1.1) == -0.5 and p(1.6) == 0.5
    assert p(1.7) == 0.0 and p(100.0) == 0.0
    # a pulse starts exactly at its edge (1 ms grid, float arithmetic)
    for t, value in p.edges():
        assert p(round(t / 1e-3) * 1e-3) == value
    assert ValveProgram(direction='retract')(1.5) == -1.0


def test_ramp():
    p = ValveProgram(on_time=1.0, ramp_time=0.1)
    assert p(1.0) == 0.0
    assert p(1.05) == pytest.approx(0.5)
    assert p(1.5) == 1.0
    assert p(1.95) == pytest.approx(0.5)
    assert p.edges()[1] == (1.9, 0.0)


@pytest.mark.parametrize('kwargs, field', [
    (dict(start_delay=-1), 'start_delay'),
    (dict(on_time=0), 'on_time'),
    (dict(pause=math.nan), 'pause'),
    (dict(repetitions=0), 'repetitions'),
    (dict(repetitions=1.5), 'repetitions'),
    (dict(amplitude=1.5), 'amplitude'),
    (dict(direction='up'), 'direction'),
    (dict(ramp_time=0.6), 'ramp_time'),
    (dict(on_time='1'), 'on_time'),
])
def test_invalid_values_name_the_field(kwargs, field):
    with pytest.raises(UserError, match=field):
        ValveProgram(**kwargs)


def test_non_finite_time_is_closed():
    assert ValveProgram()(math.nan) == 0.0
