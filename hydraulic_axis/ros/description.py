# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The axis as a robot description (URDF), from the model parameters, and its ros2_control block.

Links: ``base_link`` (the mounting), ``cylinder`` (the barrel, fixed; the frame_id of the
plant's joint_states and pressures) and ``rod`` (piston + rod), joined by the prismatic joint
``piston`` along the cylinder's x axis: 0 = retracted, ``cylinder.stroke`` = extended. Its
effort limit is the largest force the supply can make, p_S * A_p (extending, rod side at tank
pressure), its velocity limit the larger of the two directions' largest speeds
(:func:`hydraulic_axis.controller.position.max_velocities`: full opening, pump delivery in pump
mode). The description is plain URDF (no xacro); :func:`ros2_control_block` gives the
``<ros2_control>`` element that puts the axis behind ros2_control with
``joint_state_topic_hardware_interface/JointStateTopicSystem``.
"""

import math
import xml.etree.ElementTree as ET

from hydraulic_axis.controller.position import max_velocities
from hydraulic_axis.ros.interface import JOINT_NAME

ROBOT_NAME = 'hydraulic_axis'
JOINT = JOINT_NAME
TOPIC_SYSTEM = 'joint_state_topic_hardware_interface/JointStateTopicSystem'
# |state - command| [m] below which JointStateTopicSystem stops publishing commands
COMMAND_THRESHOLD = 0.001


def joint_limits(params) -> dict:
    """Limits of joint ``piston``: lower, upper [m], effort [N], velocity [m/s]."""
    p_s = params.supply.pressure if params.supply.mode == 'constant' else \
        params.supply.relief_pressure
    return {'lower': 0.0, 'upper': params.cylinder.stroke,
            'effort': p_s * params.cylinder.piston_area,
            'velocity': max(max_velocities(params))}


def _g(value) -> str:
    return f'{value:.9g}'


def _visual(link, length, radius, x0, rgba, name):
    visual = ET.SubElement(link, 'visual')
    # a URDF cylinder's axis is its z axis: turned onto x, centred at x0 + length / 2
    ET.SubElement(visual, 'origin', xyz=f'{_g(x0 + length / 2)} 0 0',
                  rpy=f'0 {_g(math.pi / 2)} 0')
    geometry = ET.SubElement(visual, 'geometry')
    ET.SubElement(geometry, 'cylinder', radius=_g(radius), length=_g(length))
    ET.SubElement(visual, 'material', name=f'{name}_colour').append(
        ET.Element('color', rgba=rgba))


def ros2_control_block(namespace='/hydraulic_axis', threshold=COMMAND_THRESHOLD,
                       params=None) -> ET.Element:
    """``<ros2_control>`` for JointStateTopicSystem on the axis topics in ``namespace``."""
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    block = ET.Element('ros2_control', name=ROBOT_NAME, type='system')
    hardware = ET.SubElement(block, 'hardware')
    ET.SubElement(hardware, 'plugin').text = TOPIC_SYSTEM
    for name, value in (('joint_commands_topic', f'{ns}/joint_commands'),
                        ('joint_states_topic', f'{ns}/joint_states'),
                        ('trigger_joint_command_threshold', _g(threshold)),
                        ('sum_wrapped_joint_states', 'false')):
        ET.SubElement(hardware, 'param', name=name).text = value
    joint = ET.SubElement(block, 'joint', name=JOINT)
    command = ET.SubElement(joint, 'command_interface', name='position')
    if params is not None:
        limits = joint_limits(params)
        ET.SubElement(command, 'param', name='min').text = _g(limits['lower'])
        ET.SubElement(command, 'param', name='max').text = _g(limits['upper'])
    position = ET.SubElement(joint, 'state_interface', name='position')
    initial = params.initial.position if params is not None else 0.0
    ET.SubElement(position, 'param', name='initial_value').text = _g(initial)
    ET.SubElement(joint, 'state_interface', name='velocity')
    ET.SubElement(joint, 'state_interface', name='effort')
    return block


def axis_urdf(params, ros2_control=False, namespace='/hydraulic_axis') -> str:
    """The URDF of the axis for ``params`` (a :class:`hydraulic_axis.model.Params`).

    ``ros2_control``: include the JointStateTopicSystem block for topics in ``namespace``.
    """
    c = params.cylinder
    bore = math.sqrt(4.0 * c.piston_area / math.pi)
    rod_d = math.sqrt(4.0 * c.piston_area * (1.0 - c.area_ratio) / math.pi)
    wall, cap = 0.006, 0.02
    limits = joint_limits(params)
    robot = ET.Element('robot', name=ROBOT_NAME)
    ET.SubElement(robot, 'link', name='base_link')
    mount = ET.SubElement(robot, 'joint', name='base_to_cylinder', type='fixed')
    ET.SubElement(mount, 'parent', link='base_link')
    ET.SubElement(mount, 'child', link='cylinder')
    ET.SubElement(mount, 'origin', xyz=f'0 0 {_g(bore / 2 + wall)}', rpy='0 0 0')
    barrel = ET.SubElement(robot, 'link', name='cylinder')
    _visual(barrel, c.stroke + 2 * cap, bore / 2 + wall, -cap, '0.55 0.57 0.6 0.5', 'barrel')
    rod = ET.SubElement(robot, 'link', name='rod')
    _visual(rod, 0.01, bore / 2, -0.005, '0.8 0.3 0.1 1', 'piston_disc')
    _visual(rod, c.stroke + cap + 0.08, rod_d / 2, 0.0, '0.85 0.85 0.85 1', 'rod')
    inertial = ET.SubElement(rod, 'inertial')
    ET.SubElement(inertial, 'origin', xyz=f'{_g((c.stroke + cap + 0.08) / 2)} 0 0',
                  rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value=_g(params.load.mass))
    m, r, length = params.load.mass, rod_d / 2, c.stroke + cap + 0.08
    i_axial, i_cross = m * r ** 2 / 2, m * (3 * r ** 2 + length ** 2) / 12
    ET.SubElement(inertial, 'inertia', ixx=_g(i_axial), ixy='0', ixz='0', iyy=_g(i_cross),
                  iyz='0', izz=_g(i_cross))
    joint = ET.SubElement(robot, 'joint', name=JOINT, type='prismatic')
    ET.SubElement(joint, 'parent', link='cylinder')
    ET.SubElement(joint, 'child', link='rod')
    ET.SubElement(joint, 'origin', xyz='0 0 0', rpy='0 0 0')
    ET.SubElement(joint, 'axis', xyz='1 0 0')
    ET.SubElement(joint, 'limit', lower=_g(limits['lower']), upper=_g(limits['upper']),
                  effort=_g(limits['effort']), velocity=_g(limits['velocity']))
    if ros2_control:
        robot.append(ros2_control_block(namespace, params=params))
    ET.indent(robot, space='  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding='unicode') + '\n'
