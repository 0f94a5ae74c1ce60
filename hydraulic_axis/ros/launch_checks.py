# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The launch files' arguments checked before any node starts (launch/*.launch.py).

``ros2 launch`` substitutes a launch argument only while it runs the launch description, so the
checks run in an ``OpaqueFunction`` (:func:`check_action`) placed before the first node: a
:class:`LaunchArgumentError` raised there ends the launch before anything starts, with
launch's one line ``[ERROR] [launch]: Caught exception in launch (see debug for traceback):
<message>`` and exit status 1 (the status ``ros2 launch`` has for every error of a launch).
Without it a preset that does not exist made launch_ros warn "Parameter file path is not a
file" and run the plant on its built-in defaults, record a bag and exit 0.

Checked: the model ``preset`` (its file exists, is YAML, every parameter in it is one the
plant declares, the model accepts the values), the ``controller`` (importable, an rclpy Node
subclass) and the ``bag`` (does not exist yet: the recorder refuses an existing one).
"""

import difflib
import os

NO_CONTROLLER = ('', 'none')


class LaunchArgumentError(Exception):
    """A launch argument that names nothing usable; the message is the one line shown."""


def presets(config):
    """The presets of the package: the ``config/*.yaml`` files with a plant section."""
    from hydraulic_axis.model.params import list_presets

    names = list_presets()
    if names:
        return names
    return sorted(name[:-5] for name in os.listdir(config) if name.endswith('.yaml'))


def plant_parameter_names():
    """Every parameter the plant node declares (model, node, rclpy's own)."""
    from hydraulic_axis.nodes.plant.parameters import ALL_PARAMETERS

    return {spec.name for spec in ALL_PARAMETERS} | {'use_sim_time',
                                                     'start_type_description_service'}


def preset_path(config, preset):
    """The file a ``preset`` argument names: ``<config>/<preset>.yaml`` for a name, and for a
    path (one with a ``/``) ``<preset>.yaml`` relative to the working directory, as the launch
    files' docs say (launch's PathJoinSubstitution alone put a relative path under config/)."""
    if os.sep in preset:
        return os.path.abspath(preset) + '.yaml'
    return os.path.join(config, preset) + '.yaml'


def check_preset(config, preset, argument='preset'):
    """The file of ``preset`` (:func:`preset_path`); LaunchArgumentError unless it is a preset
    the plant takes as it is."""
    from hydraulic_axis.model import ParamError, Params
    from hydraulic_axis.model.params import params_from_ros_yaml, SPECS_BY_NAME
    from hydraulic_axis.yamlutil import safe_load, YAMLError

    path = preset_path(config, preset)
    available = ', '.join(presets(config))
    if not preset or not os.path.isfile(path):
        raise LaunchArgumentError(
            f'{argument}:={preset}: no file {path}; the presets: {available} (or the path of a '
            f'.yaml file of your own, without its suffix)')
    try:
        with open(path, encoding='utf-8') as f:
            data = safe_load(f)
    except (OSError, UnicodeDecodeError) as exc:
        raise LaunchArgumentError(f'{argument}:={preset}: cannot read {path} '
                                  f'({getattr(exc, "strerror", None) or exc})') from None
    except YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        at = f' (line {mark.line + 1})' if mark is not None else ''
        raise LaunchArgumentError(f'{argument}:={preset}: {path} is not YAML{at}') from None
    try:
        flat = params_from_ros_yaml(data, path, node='plant')
    except ParamError as exc:
        raise LaunchArgumentError(f'{argument}:={preset}: {exc}') from None
    known = plant_parameter_names()
    for name in sorted(flat):
        if name not in known:
            close = difflib.get_close_matches(name, sorted(known), n=1)
            hint = f'; did you mean {close[0]}?' if close else ''
            raise LaunchArgumentError(f'{argument}:={preset}: {path}: parameter {name}: the '
                                      f'plant has no such parameter{hint}')
    try:
        Params.from_flat({k: v for k, v in flat.items() if k in SPECS_BY_NAME})
    except ParamError as exc:
        raise LaunchArgumentError(f'{argument}:={preset}: {path}: {exc}') from None
    return path


def check_controller(spec):
    """``controller``: none, or a controller the plant can compose."""
    if spec in NO_CONTROLLER:
        return
    from hydraulic_axis.errors import UserError
    from hydraulic_axis.nodes.plant.composed_controllers import controller_class

    try:
        controller_class(spec)
    except UserError as exc:
        raise LaunchArgumentError(f'controller:={spec}: {exc}') from None


def check_bag(bag, argument='bag'):
    """The bag directory must not exist yet (the recorder would refuse it)."""
    if not bag:
        raise LaunchArgumentError(f'{argument}:=: an empty bag name')
    if os.path.lexists(bag):
        raise LaunchArgumentError(f'{argument}:={bag}: {os.path.abspath(bag)} exists (the '
                                  f'recorder writes a new bag only; name another one)')


def check_lab_bench(context, config):
    """The arguments of lab_bench.launch.py (``context``: the launch context); the actions
    that set ``preset`` to the absolute path of its file without the suffix (what the launch
    file joins to the config directory)."""
    from launch.actions import SetLaunchConfiguration

    conf = context.launch_configurations
    path = check_preset(config, conf['preset'])
    check_controller(conf['controller'])
    check_bag(conf['bag'])
    return [SetLaunchConfiguration('preset', path[:-len('.yaml')])]


def check_two_axes(context, config, axes):
    """The arguments of two_axes.launch.py, each axis's before any axis starts."""
    conf = context.launch_configurations
    namespaces = []
    for index in range(1, axes + 1):
        check_preset(config, conf[f'preset_{index}'], argument=f'preset_{index}')
        namespaces.append(conf[f'axis_{index}'])
    if len(set(namespaces)) != len(namespaces):
        raise LaunchArgumentError(f'axis_1 .. axis_{axes}: the axes need namespaces of their '
                                  f'own, got {", ".join(namespaces)}')
    for namespace in namespaces:
        check_bag(f'{conf["bag"]}_{namespace}', argument=f'bag (axis {namespace})')


def check_action(check, *args):
    """An ``OpaqueFunction`` running ``check(context, *args)`` (the actions it returns, if
    any: launch configurations); it starts nothing."""
    from launch.actions import OpaqueFunction

    def run(context):
        return check(context, *args)

    return OpaqueFunction(function=run)
