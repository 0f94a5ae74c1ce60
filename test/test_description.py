# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The URDF of the axis: well-formed, parsed by urdf_parser_py, limits from the preset."""

import xml.etree.ElementTree as ET

import pytest
from urdf_parser_py.urdf import URDF

from hydraulic_axis.controller.position import full_opening_velocities, max_velocities
from hydraulic_axis.model import list_presets, load_preset
from hydraulic_axis.ros.description import axis_urdf, joint_limits

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)


@pytest.mark.parametrize('preset', list_presets())
def test_urdf_parses_and_its_piston_limits_match_the_preset(preset):
    params = load_preset(preset)
    text = axis_urdf(params)
    root = ET.fromstring(text)
    assert root.tag == 'robot' and root.get('name') == 'hydraulic_axis'
    links = {link.get('name') for link in root.findall('link')}
    assert links == {'base_link', 'cylinder', 'rod'}
    piston = root.find("joint[@name='piston']")
    assert piston.get('type') == 'prismatic'
    assert piston.find('parent').get('link') == 'cylinder'
    assert piston.find('child').get('link') == 'rod'
    limit = piston.find('limit')
    p_s = params.supply.pressure if params.supply.mode == 'constant' else \
        params.supply.relief_pressure
    assert float(limit.get('lower')) == 0.0
    assert float(limit.get('upper')) == pytest.approx(params.cylinder.stroke, rel=1e-9)
    assert float(limit.get('effort')) == pytest.approx(p_s * params.cylinder.piston_area,
                                                       rel=1e-9)
    v_max = max(max_velocities(params))
    assert float(limit.get('velocity')) == pytest.approx(v_max, rel=1e-8)
    assert v_max <= max(full_opening_velocities(params))
    if params.supply.mode == 'pump':   # no faster than the pump fills the smaller chamber B
        a_b = params.cylinder.area_ratio * params.cylinder.piston_area
        q = params.supply.pump_displacement * params.supply.pump_speed
        assert v_max <= q / a_b * (1 + 1e-12)

    robot = URDF.from_xml_string(text)
    joint = robot.joint_map['piston']
    assert joint.type == 'prismatic' and joint.axis == [1.0, 0.0, 0.0]
    assert joint.limit.upper == pytest.approx(params.cylinder.stroke)
    assert joint.limit.effort == pytest.approx(joint_limits(params)['effort'])
    assert robot.get_root() == 'base_link'
    assert robot.get_chain('base_link', 'rod', links=False) == ['base_to_cylinder', 'piston']
    assert robot.link_map['rod'].inertial.mass == pytest.approx(params.load.mass)


def test_paper_rig_figures():
    limits = joint_limits(load_preset('paper_simulation'))
    assert limits['upper'] == 0.2                              # 200 mm stroke
    assert limits['effort'] == pytest.approx(210e5 * 1.25e-3)  # 26.25 kN


def test_config_urdfs_are_the_generated_ones():
    from hydraulic_axis.paths import config_dir
    params = load_preset()
    assert (config_dir() / 'hydraulic_axis.urdf').read_text() == axis_urdf(params)
    assert (config_dir() / 'hydraulic_axis_ros2_control.urdf').read_text() == \
        axis_urdf(params, ros2_control=True)
