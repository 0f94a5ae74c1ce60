# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""config/foxglove_layout.json: a complete layout whose every path exists on the axis topics."""

import json
import re

from diagnostic_msgs.msg import DiagnosticArray
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from hydraulic_axis.paths import config_dir
from hydraulic_axis.testing import plant_topics

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)

NS = '/hydraulic_axis'
LAYOUT = config_dir() / 'foxglove_layout.json'
TOPICS = {**{f'{NS}/{name}': cls for name, cls in plant_topics(pump=True).items()},
          f'{NS}/valve_command': Float64, f'{NS}/valve_state': JointState,
          f'{NS}/robot_description': String, '/diagnostics': DiagnosticArray}


def leaves(node):
    if isinstance(node, str):
        return [node]
    assert node['direction'] in ('row', 'column') and 0 < node['splitPercentage'] < 100
    return leaves(node['first']) + leaves(node['second'])


def resolve(path):
    """Message class of the topic and the field of a Foxglove message path ('/t.a[0]')."""
    topic, _, field = path.partition('.')
    cls = TOPICS[topic]
    name = re.fullmatch(r'([a-z_]+)(\[\d+\])?', field)
    assert name, path
    fields = cls.get_fields_and_field_types()
    assert name.group(1) in fields, path
    kind = fields[name.group(1)]
    assert (kind.startswith('sequence<double') if name.group(2) else kind == 'double'), path
    return cls


def test_layout_panels_and_tree_match():
    data = json.loads(LAYOUT.read_text())
    assert set(data) >= {'configById', 'layout', 'globalVariables', 'userNodes',
                         'playbackConfig'}
    panels = leaves(data['layout'])
    assert sorted(panels) == sorted(data['configById'])
    kinds = {p.split('!')[0] for p in panels}
    assert kinds == {'Plot', '3D', 'DiagnosticSummary'}


def test_every_plot_path_is_a_double_field_of_an_axis_topic():
    config = json.loads(LAYOUT.read_text())['configById']
    plotted = set()
    for panel, settings in config.items():
        if not panel.startswith('Plot!'):
            continue
        for p in settings['paths']:
            cls = resolve(p['value'])
            plotted.add(p['value'].split('.')[0])
            stamped = 'header' in cls.get_fields_and_field_types()
            assert p['timestampMethod'] == ('headerStamp' if stamped else 'receiveTime')
    assert {f'{NS}/pressure_a', f'{NS}/pressure_b', f'{NS}/joint_states', f'{NS}/valve_command',
            f'{NS}/flow_a', f'{NS}/flow_b'} <= plotted


def test_3d_panel_shows_the_robot_description_moved_by_joint_states():
    config = json.loads(LAYOUT.read_text())['configById']
    layers = config['3D!axis']['layers']
    urdf = next(layer for layer in layers.values() if layer['layerId'] == 'foxglove.Urdf')
    assert urdf['sourceType'] == 'topic' and urdf['topic'] == f'{NS}/robot_description'
    assert urdf['controlMode'] == 'jointStates'
    assert urdf['jointStatesTopic'] == f'{NS}/joint_states'
    assert config['DiagnosticSummary!axis']['topicToRender'] == '/diagnostics'
