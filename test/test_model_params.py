# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Parameter specs, validation, presets and the derivation of the preset's valve coefficients."""

import math

import pytest
import yaml

from hydraulic_axis.errors import UserError
from hydraulic_axis.model import (DEFAULT_PRESET, list_presets, load_params, load_preset,
                                  PARAM_SPECS, ParamError, Params)
from hydraulic_axis.model.operating_point import BAR, derive, LPM
from hydraulic_axis.model.params import params_from_ros_yaml, SPECS_BY_NAME
from hydraulic_axis.paths import config_dir

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat


def test_specs_are_complete_and_self_describing():
    names = [s.name for s in PARAM_SPECS]
    assert len(names) == len(set(names))
    flat = Params().to_flat()
    assert list(flat) == names
    for spec in PARAM_SPECS:
        assert '.' in spec.name
        assert spec.description
        if spec.type is float:
            assert spec.unit == '' or spec.unit in spec.description or spec.name.endswith(
                'area_ratio')
            assert spec.min is None or spec.default >= spec.min
            assert spec.max is None or spec.default <= spec.max
        assert spec.check(spec.default) == spec.default


def test_from_flat_round_trip_and_base():
    p = Params.from_flat({'friction.coulomb': 150, 'supply.mode': 'pump'})
    assert p.friction.coulomb == 150.0 and isinstance(p.friction.coulomb, float)
    assert p.supply.mode == 'pump'
    q = Params.from_flat(p.to_flat())
    assert q == p
    r = Params.from_flat({'load.mass': 3.0}, base=p)
    assert r.friction.coulomb == 150.0 and r.load.mass == 3.0
    with pytest.raises(dataclass_frozen_error()):
        p.friction.coulomb = 1.0


def dataclass_frozen_error():
    import dataclasses
    return dataclasses.FrozenInstanceError


@pytest.mark.parametrize('name, value, words', [
    ('friction.coulomb', -1.0, ['friction.coulomb', 'N', '0 <= value <= 100000', '-1.0']),
    ('load.mass', 0.0, ['load.mass', 'kg', '0.1', '0.0']),
    ('fluid.bulk_modulus', math.nan, ['fluid.bulk_modulus', 'Pa', 'nan']),
    ('supply.mode', 'hose', ['supply.mode', "'constant'", "'pump'", 'hose']),
    ('cylinder.stroke', 'long', ['cylinder.stroke', 'not a number']),
    ('cylinder.stroke', True, ['cylinder.stroke']),
    ('nonsense.name', 1.0, ['unknown parameter', 'nonsense.name']),
])
def test_validation_names_parameter_unit_range_and_value(name, value, words):
    with pytest.raises(ParamError) as info:
        Params.from_flat({name: value})
    for word in words:
        assert word in str(info.value)
    assert isinstance(info.value, UserError) and isinstance(info.value, ValueError)


def test_cross_parameter_checks():
    with pytest.raises(ParamError, match='initial.position'):
        Params.from_flat({'initial.position': 0.3})
    with pytest.raises(ParamError, match='line.length_a, line.diameter_a'):
        Params.from_flat({'line.length_a': 0.01, 'line.diameter_a': 1e-3,
                          'cylinder.dead_volume_a': 0.0})
    with pytest.raises(ParamError, match='transition_pressure'):
        Params.from_flat({'supply.pressure': 2e5, 'valve.transition_pressure': 1e5})
    with pytest.raises(ParamError, match='too stiff'):
        Params.from_flat({'line.length_a': 0.01, 'line.diameter_a': 1e-3,
                          'cylinder.dead_volume_a': 1e-7, 'valve.cv_pa': 1e-5,
                          'valve.transition_pressure': 1e3, 'fluid.bulk_modulus': 1e10})
    # transmission lines need a grid: a 1 cm line has no 4-reach grid at 1 ms
    with pytest.raises(ParamError, match='line.length_a, line.length_b: no transmission-line'):
        Params.from_flat({'line.model': 'transmission', 'line.length_a': 0.01})
    with pytest.raises(ParamError, match='valve.overlap_pa'):
        Params.from_flat({'valve.overlap_pa': 0.7})


def test_line_grid_fits_the_step_and_moves_the_wave_speed_little():
    rig = load_preset().replace(line__model='transmission')
    c0 = math.sqrt(rig.line.bulk_modulus / rig.fluid.density)
    for dt in (1e-3, 5e-4, 1e-4, 1e-5):
        grid = rig.line_grid(dt)
        assert grid.speed_nominal == pytest.approx(c0)
        assert math.isclose(grid.time_step * grid.steps, dt)
        for n, c, dx, length in zip(grid.segments, grid.speed, grid.dx,
                                    (rig.line.length_a, rig.line.length_b)):
            assert n >= 4
            assert abs(c / c0 - 1.0) <= 0.02
            assert (n + 0.5) * dx == pytest.approx(length)       # reaches + lumped half reach
            assert dx == pytest.approx(c * grid.time_step)       # Courant number 1
        assert rig.substeps(dt) % grid.steps == 0
    # the paper's lines at 1 ms: 4 line steps of 250 us, 5 reaches, c +1.2 %
    grid = rig.line_grid(1e-3)
    assert (grid.steps, grid.segments) == (4, (5, 5))
    assert grid.resistance[0] == pytest.approx(128 * 0.04 * 2.0 / (math.pi * 0.008 ** 4))


def test_presets_load_and_default_is_paper_simulation():
    assert DEFAULT_PRESET in list_presets()
    assert {'lab_rig', 'lab_rig_proportional'} <= set(list_presets())
    rig = load_preset()
    assert rig == Params()   # the built-in defaults are the paper's simulation
    pump = load_preset('lab_rig')
    assert pump.supply.mode == 'pump'
    assert math.isclose(pump.pump_flow / LPM, 15.768, rel_tol=1e-4)
    with pytest.raises(ParamError, match='unknown preset'):
        load_preset('nope')


def test_preset_file_is_ros_params_form_with_comment_on_every_value():
    for name in ('paper_simulation', 'lab_rig', 'lab_rig_proportional'):
        path = config_dir() / f'{name}.yaml'
        data = yaml.safe_load(path.read_text())
        assert list(data) == ['/**/plant']
        assert 'ros__parameters' in data['/**/plant']
        flat = params_from_ros_yaml(data)
        assert sorted(flat) == sorted(s.name for s in PARAM_SPECS)   # every parameter given
        for key, value in flat.items():   # exact YAML types, as rclpy requires (no int for float)
            assert type(value) is SPECS_BY_NAME[key].type, key
        for line in path.read_text().splitlines():
            if ':' in line and not line.lstrip().startswith('#') and line.strip()[-1] != ':':
                assert '#' in line, f'{name}: value without source comment: {line!r}'


def test_valve_coefficients_are_derived_from_reported_operating_point():
    rig = load_preset()
    op = derive(p_s=rig.supply.pressure, area=rig.cylinder.piston_area,
                alpha=rig.cylinder.area_ratio, viscous=rig.friction.viscous,
                coulomb=rig.friction.coulomb, stribeck_force=rig.friction.stribeck,
                stribeck_velocity=rig.friction.stribeck_velocity)
    assert math.isclose(op.velocity, 0.212, rel_tol=1e-9)
    assert math.isclose(op.friction, 246.64, abs_tol=0.01)
    assert math.isclose(op.p_a / BAR, 6.036, abs_tol=1e-3)
    assert math.isclose(op.q_b / LPM, 9.9375, rel_tol=1e-9)
    assert math.isclose(rig.valve.cv_pa, op.cv_pa, rel_tol=1e-4)
    assert math.isclose(rig.valve.cv_bt, op.cv_bt, rel_tol=1e-4)
    # the paper's 4 bar / 6.5 bar pair needs (almost) no friction: inconsistency 2
    assert abs((4.0 - 0.625 * 6.5) * BAR * 0.00125) < 10.0
    # assumed spool symmetry for retraction
    assert rig.valve.cv_pb == rig.valve.cv_pa and rig.valve.cv_at == rig.valve.cv_bt


def test_load_params_errors_name_the_file(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**/plant:\n  ros__parameters:\n    friction:\n      coulomb: -5\n')
    with pytest.raises(ParamError, match=r'bad\.yaml: friction\.coulomb.*-5'):
        load_params(bad)
    broken = tmp_path / 'broken.yaml'
    broken.write_text('/**/plant: [unclosed\n')
    with pytest.raises(ParamError, match='broken.yaml: not valid YAML'):
        load_params(broken)
    with pytest.raises(ParamError, match='cannot read'):
        load_params(tmp_path / 'missing.yaml')
    good = tmp_path / 'good.yaml'
    good.write_text('/**/plant:\n  ros__parameters:\n    load:\n      mass: 5.0\n')
    assert load_params(good).load.mass == 5.0


def test_spec_parse_command_line_text():
    assert SPECS_BY_NAME['friction.coulomb'].parse('150') == 150.0
    assert SPECS_BY_NAME['supply.mode'].parse('pump') == 'pump'
    with pytest.raises(ParamError, match='expected a number'):
        SPECS_BY_NAME['friction.coulomb'].parse('abc')


def test_params_file_with_several_nodes_and_node_parameters(tmp_path):
    path = tmp_path / 'lab.yaml'
    path.write_text('/**/valve_command:\n  ros__parameters:\n    on_time: 0.5\n'
                    '/**/plant:\n  ros__parameters:\n    clock: simulated\n'
                    '    friction:\n      coulomb: 123.0\n')
    with pytest.raises(ParamError, match="unknown parameter 'clock'"):
        load_params(path)
    assert load_params(path, ignore_unknown=True).friction.coulomb == 123.0
    other = tmp_path / 'other.yaml'
    other.write_text('/**/recorder:\n  ros__parameters:\n    topic: x\n')
    with pytest.raises(ParamError, match="no ros__parameters section for node 'plant'"):
        load_params(other)


def test_a_line_time_step_too_fine_for_a_grid_is_refused_by_name():
    """A step that divides the plant step but asks for more than LINE_MAX_STEPS line steps
    (1e-9 s: a million; the grid would not fit in memory) is a ParamError, not a MemoryError;
    the property test found one."""
    params = load_preset('paper_simulation').replace(line__model='transmission')
    with pytest.raises(ParamError, match=r'line.time_step: 1e-09 s is 1000000 line steps'):
        params.replace(line__time_step=1e-9).line_nodes(1e-3)
    assert params.replace(line__time_step=5e-6).line_nodes(1e-3) > 1   # 200 steps: allowed
