# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Property test: every parameter set the validation accepts gives finite, bounded states."""

import math
import os

from hypothesis import assume, given, HealthCheck, settings, strategies as st
import numpy as np
import pytest

from hydraulic_axis.model import PARAM_SPECS, ParamError, Params, Plant

pytestmark = [pytest.mark.quick, pytest.mark.slow]   # seconds each: not in make test-quick


def value_strategy(spec):
    if spec.choices is not None:
        return st.sampled_from(spec.choices)
    lo, hi = spec.min, spec.max
    if spec.name == 'initial.position':
        return st.just(None)            # drawn as a fraction of the stroke below
    edges = st.sampled_from([lo, hi, spec.default])
    if lo is not None and lo > 0 and hi / lo > 100:
        inner = st.floats(math.log10(lo), math.log10(hi)).map(
            lambda e: min(max(10 ** e, lo), hi))
    elif lo == 0.0 and hi > 0:
        inner = st.one_of(st.just(0.0), st.floats(-8, 0).map(lambda e: hi * 10 ** e))
    else:
        inner = st.floats(lo, hi)
    return st.one_of(edges, inner, inner)


param_sets = st.fixed_dictionaries({spec.name: value_strategy(spec) for spec in PARAM_SPECS})
commands = st.lists(st.tuples(st.floats(-3.0, 3.0, allow_nan=False), st.integers(1, 15)),
                    min_size=1, max_size=8)


@settings(max_examples=int(os.environ.get('HYPOTHESIS_EXAMPLES', '120')), deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(flat=param_sets, program=commands, position=st.floats(0.0, 1.0))
def test_no_nan_or_inf_for_any_accepted_parameter_set(flat, program, position):
    flat = dict(flat)
    flat['initial.position'] = position * flat['cylinder.stroke']
    try:
        params = Params.from_flat(flat)
        plant = Plant(params)
    except ParamError:   # rejected by validation (or a valve model valve.py does not have)
        assume(False)
    for u, repeat in program:
        for _ in range(repeat):
            s = plant.step(u)
            values = np.array([v for name, v in zip(s._fields, s) if name != 'end_stop'],
                              dtype=float)
            assert np.all(np.isfinite(values)), (s, params)
            assert 0.0 <= s.x <= params.cylinder.stroke
            for p in (s.p_a, s.p_b, s.p_a_valve, s.p_b_valve):
                assert p >= params.fluid.cavitation_pressure
            assert s.void_a >= 0.0 and s.void_b >= 0.0
            assert -1.0 <= s.spool <= 1.0
            assert s.end_stop in (-1, 0, 1)
