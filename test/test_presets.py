# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Presets with provenance: every value tagged, derived values recomputed, the rig's physics."""

import math
import re

import numpy as np
import pytest
import yaml

from hydraulic_axis.model import list_presets, load_preset, PARAM_SPECS, Params, simulate
from hydraulic_axis.model.params import params_from_ros_yaml, SPECS_BY_NAME
from hydraulic_axis.model.valve import flow_coefficient
from hydraulic_axis.paths import config_dir

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

LPM = 1e-3 / 60.0
BAR = 1e5
PRESETS = ('paper_simulation', 'lab_rig', 'lab_rig_proportional')
TAG = re.compile(r'#\s*(paper|derived|assumed|datasheet (S\d+)):')


def text(name):
    return (config_dir() / f'{name}.yaml').read_text()


def sources(name):
    """Source keys S<n> defined in the preset's header (and in lab_rig's, which it cites)."""
    found = set(re.findall(r'^#\s+(S\d+) ', text(name), re.M))
    if 'as in config/lab_rig.yaml' in text(name):
        found |= sources('lab_rig')
    return found


@pytest.mark.parametrize('name', PRESETS)
def test_preset_gives_every_parameter_with_a_provenance_tag(name):
    assert name in list_presets()
    data = yaml.safe_load(text(name))
    assert list(data) == ['/**/plant']
    flat = params_from_ros_yaml(data)
    assert sorted(flat) == sorted(s.name for s in PARAM_SPECS)
    for key, value in flat.items():
        assert type(value) is SPECS_BY_NAME[key].type, key
    defined = sources(name)
    tagged = 0
    for line in text(name).splitlines():
        if line.lstrip().startswith('#') or ':' not in line or line.strip().endswith(':'):
            continue
        match = TAG.search(line)
        assert match, f'{name}: value without a paper/datasheet/derived/assumed tag: {line!r}'
        if match.group(2):
            assert match.group(2) in defined, f'{name}: {match.group(2)} is not listed: {line!r}'
        tagged += 1
    assert tagged == len(PARAM_SPECS)


def test_paper_simulation_is_the_built_in_default():
    assert load_preset('paper_simulation') == Params()
    if 'paper_simulation' in list_presets():     # the name it had before; removed at merge time
        assert load_preset('paper_simulation') == load_preset('paper_simulation')


@pytest.mark.parametrize('name, q_lpm, dp_bar', [
    ('lab_rig', 30.0, 5.0), ('lab_rig_proportional', 24.0, 35.0)])
def test_flow_coefficients_follow_from_the_stated_nominal_flow(name, q_lpm, dp_bar):
    assert f'Q_N = {q_lpm:g} l/min at Delta p_N = {dp_bar:g} bar per control edge' in ' '.join(
        line.lstrip('# ') for line in text(name).splitlines())
    cv = flow_coefficient(q_lpm * LPM, dp_bar * BAR, edges=1)
    v = load_preset(name).valve
    for edge in (v.cv_pa, v.cv_at, v.cv_pb, v.cv_bt):
        assert edge == pytest.approx(cv, rel=1e-7)


def test_lab_rig_derived_values():
    rig = load_preset('lab_rig')
    # ISO VG 46: nu = 46 mm^2/s at 40 degC; mu = rho nu
    assert rig.fluid.viscosity == pytest.approx(rig.fluid.density * 46e-6, rel=1e-12)
    # ISO 6403 switching times 30 ms on / 15 ms off split 1/3 dead time, 2/3 travel
    v = rig.valve
    assert (v.dead_time_on, v.travel_time_on) == pytest.approx((0.030 / 3, 0.030 * 2 / 3))
    assert (v.dead_time_off, v.travel_time_off) == pytest.approx((0.015 / 3, 0.015 * 2 / 3))
    assert v.model == 'solenoid' and rig.line.model == 'transmission'
    assert rig.supply.mode == 'pump'
    assert rig.pump_flow / LPM == pytest.approx(15.768, rel=1e-4)
    # the paper's geometry, friction and load are the paper simulation's
    paper = load_preset('paper_simulation')
    for group in ('cylinder', 'friction', 'load', 'initial'):
        assert getattr(rig, group) == getattr(paper, group), group
    for field in ('length_a', 'length_b', 'diameter_a', 'diameter_b'):
        assert getattr(rig.line, field) == getattr(paper.line, field), field


@pytest.mark.parametrize('name', ['lab_rig', 'lab_rig_proportional'])
def test_lab_rig_supply_pressure_follows_the_load_and_the_valve(name):
    params = load_preset(name)
    trace = simulate(params, lambda t: 1.0 if 1.0 <= t < 2.0 else 0.0, 2.2)
    t = trace.t
    stop = t[np.argmax((t >= 1.0) & (trace.end_stop == 1))]
    steady = (t > 1.4) & (t < stop - 0.05)
    assert steady.sum() > 300
    med = {k: float(np.median(getattr(trace, k)[steady]))
           for k in ('v', 'q_a', 'q_b', 'p_s', 'p_a_valve', 'p_b_valve', 'p_a', 'p_b')}
    # the pump sets the speed (no relief flow during the motion) ...
    a = params.cylinder.piston_area
    assert med['v'] * a == pytest.approx(params.pump_flow, rel=0.01)
    assert med['q_a'] == pytest.approx(params.pump_flow, rel=0.01)
    # ... and the supply pressure is what load and valve ask for: the orifice law of the fully
    # open P->A and B->T edges, far below the relief setting (not a fitted 204 bar drop)
    v = params.valve
    assert med['p_s'] - med['p_a_valve'] == pytest.approx((med['q_a'] / v.cv_pa) ** 2, rel=0.03)
    assert med['p_b_valve'] == pytest.approx((med['q_b'] / v.cv_bt) ** 2, rel=0.03)
    assert med['p_s'] < 0.2 * params.supply.relief_pressure
    # the laminar line losses 128 mu L Q / (pi d^4) sit between valve port and chamber
    line = params.line
    loss_a = 128 * params.fluid.viscosity * line.length_a * med['q_a'] / (
        math.pi * line.diameter_a ** 4)
    assert med['p_a_valve'] - med['p_a'] == pytest.approx(loss_a, rel=0.05)
    # after the end stop the pump charges the supply to the relief setting again
    assert trace.p_s[np.searchsorted(t, 2.0) - 1] > params.supply.relief_pressure
