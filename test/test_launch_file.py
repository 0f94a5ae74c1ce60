# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""launch/*.launch.py against the launch and launch_ros releases of ROS 2 Jazzy.

Neither launch nor launch_ros is installable from a package registry (no wheel on PyPI), so the
files are checked in two ways:

- statically, always: every name imported from launch / launch_ros exists in the Jazzy release,
  every call of one of them passes only arguments that the Jazzy signature accepts, and no
  argument typed ``SomeSubstitutionsType`` (text and substitutions) gets a nested list, the
  very thing that made Jazzy's ``PathJoinSubstitution`` raise ``TypeError: Failed to normalize
  given item of type '<class 'list'>'``. The signatures below were read from the sources of
  ros2/launch at tag 3.4.3 (the head of branch jazzy) and ros2/launch_ros at tag 0.26.6 (head
  of jazzy); each entry names its file.
- with the real API and the real tools, where they are installed (``make ros-tools``, or a Jazzy
  machine): test/test_ros2_toolchain.py builds the package with colcon, builds both installed
  launch descriptions and runs every launch command of the README with ``ros2 launch``.
"""

import ast
import datetime
from pathlib import Path
import py_compile
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_DIR = ROOT / 'launch'
LAB_BENCH = LAUNCH_DIR / 'lab_bench.launch.py'
TWO_AXES = LAUNCH_DIR / 'two_axes.launch.py'
LAUNCH_FILES = sorted(LAUNCH_DIR.glob('*.launch.py'))

# Names each Jazzy module exports (its __init__.py __all__).
EXPORTS = {
    # launch/launch/__init__.py
    'launch': {'actions', 'conditions', 'descriptions', 'events', 'frontend', 'logging',
               'substitutions', 'Action', 'Condition', 'Event', 'EventHandler',
               'InvalidLaunchFileError', 'LaunchContext', 'LaunchDescription',
               'LaunchDescriptionEntity', 'LaunchDescriptionSource', 'LaunchIntrospector',
               'LaunchService', 'SomeEntitiesType', 'SomeSubstitutionsType', 'Substitution'},
    # launch/launch/actions/__init__.py
    'launch.actions': {
        'AppendEnvironmentVariable', 'DeclareLaunchArgument', 'EmitEvent', 'ExecuteLocal',
        'ExecuteProcess', 'GroupAction', 'IncludeLaunchDescription', 'LogInfo',
        'OpaqueCoroutine', 'OpaqueFunction', 'PopEnvironment', 'PopLaunchConfigurations',
        'PushEnvironment', 'PushLaunchConfigurations', 'ResetEnvironment',
        'ResetLaunchConfigurations', 'RegisterEventHandler', 'SetEnvironmentVariable',
        'SetLaunchConfiguration', 'Shutdown', 'TimerAction', 'UnregisterEventHandler',
        'UnsetEnvironmentVariable', 'UnsetLaunchConfiguration'},
    # launch/launch/substitutions/__init__.py
    'launch.substitutions': {
        'AllSubstitution', 'AndSubstitution', 'AnySubstitution', 'AnonName', 'Command',
        'EqualsSubstitution', 'EnvironmentVariable', 'FileContent', 'FindExecutable',
        'IfElseSubstitution', 'LaunchConfiguration', 'LaunchLogDir', 'LocalSubstitution',
        'NotSubstitution', 'NotEqualsSubstitution', 'OrSubstitution', 'PathJoinSubstitution',
        'PythonExpression', 'SubstitutionFailure', 'TextSubstitution', 'ThisLaunchFile',
        'ThisLaunchFileDir'},
    # launch/launch/conditions/__init__.py
    'launch.conditions': {'evaluate_condition_expression', 'IfCondition',
                          'InvalidConditionExpressionError', 'LaunchConfigurationEquals',
                          'LaunchConfigurationNotEquals', 'UnlessCondition'},
    # launch/launch/events/__init__.py
    'launch.events': {'matches_action', 'process', 'ExecutionComplete',
                      'IncludeLaunchDescription', 'Shutdown', 'TimerEvent'},
    # launch/launch/events/process/__init__.py
    'launch.events.process': {
        'matches_executable', 'matches_name', 'matches_pid', 'ProcessExited', 'ProcessIO',
        'ProcessStarted', 'ProcessStderr', 'ProcessStdin', 'ProcessStdout',
        'ProcessTargetedEvent', 'RunningProcessEvent', 'ShutdownProcess', 'SignalProcess'},
    # launch/launch/event_handlers/__init__.py
    'launch.event_handlers': {'OnExecutionComplete', 'OnIncludeLaunchDescription',
                              'OnProcessExit', 'OnProcessIO', 'OnProcessStart', 'OnShutdown'},
    # launch/launch/launch_description_sources/__init__.py
    'launch.launch_description_sources': {
        'AnyLaunchDescriptionSource', 'FrontendLaunchDescriptionSource',
        'PythonLaunchDescriptionSource'},
    # launch_ros/launch_ros/actions/__init__.py
    'launch_ros.actions': {
        'ComposableNodeContainer', 'LifecycleNode', 'LifecycleTransition',
        'LoadComposableNodes', 'Node', 'PushROSNamespace', 'PushRosNamespace', 'ROSTimer',
        'RosTimer', 'SetParameter', 'SetParametersFromFile', 'SetRemap', 'SetROSLogDir',
        'SetUseSimTime'},
    # launch_ros/launch_ros/parameter_descriptions.py (its classes; the module has no __all__)
    'launch_ros.parameter_descriptions': {'Parameter', 'ParameterFile', 'ParameterValue'},
    # ament_index (ament_index_python 1.8, installed here)
    'ament_index_python.packages': {'get_package_share_directory'},
}

# Parameter kinds: 'subs' = SomeSubstitutionsType (Text, Substitution or an iterable of them),
# 'subs_list' = Iterable[Union[Text, Substitution]], None = anything else.
ACTION = {'condition': None}  # launch/launch/action.py: Action.__init__(self, *, condition)
EXECUTE_LOCAL = {  # launch/launch/actions/execute_local.py: ExecuteLocal.__init__
    'shell': None, 'sigterm_timeout': 'subs', 'sigkill_timeout': 'subs', 'emulate_tty': None,
    'output': 'subs', 'output_format': None, 'cached_output': None, 'log_cmd': None,
    'on_exit': None, 'respawn': None, 'respawn_delay': None, 'respawn_max_retries': None,
    **ACTION}
EXECUTE_PROCESS = {  # launch/launch/actions/execute_process.py (cmd is set by Node)
    'prefix': 'subs', 'cwd': 'subs', 'env': None, 'additional_env': None, **EXECUTE_LOCAL}


def signature(positional=(), required=(), keywords=None):
    """Accepted call: positional (name, kind) in order, then keyword-only names with kinds."""
    positional = list(positional)
    kinds = dict(positional)
    kinds.update(keywords or {})
    return {'positional': [name for name, _ in positional], 'kinds': kinds,
            'required': set(required)}


SIGNATURES = {
    # launch_ros/launch_ros/parameter_descriptions.py: ParameterValue(value, *, value_type)
    'ParameterValue': signature([('value', None)], ['value'], {'value_type': None}),
    # launch/launch/launch_description.py
    'LaunchDescription': signature([('initial_entities', None)],
                                   keywords={'deprecated_reason': None}),
    # launch/launch/actions/declare_launch_argument.py
    'DeclareLaunchArgument': signature(
        [('name', None)], ['name'],
        {'default_value': 'subs', 'description': None, 'choices': None, **ACTION}),
    # launch/launch/actions/register_event_handler.py
    'RegisterEventHandler': signature([('event_handler', None)], ['event_handler'], ACTION),
    # launch/launch/actions/shutdown_action.py: Shutdown(*, reason, **kwargs) -> EmitEvent
    'Shutdown': signature(keywords={'reason': None, **ACTION}),
    # launch/launch/actions/emit_event.py
    'EmitEvent': signature(required=['event'], keywords={'event': None, **ACTION}),
    # launch/launch/actions/opaque_function.py: OpaqueFunction(*, function, args, kwargs)
    'OpaqueFunction': signature(required=['function'],
                                keywords={'function': None, 'args': None, 'kwargs': None,
                                          **ACTION}),
    # launch/launch/actions/group_action.py
    'GroupAction': signature([('actions', None)], ['actions'],
                             {'scoped': None, 'forwarding': None,
                              'launch_configurations': None, **ACTION}),
    # launch/launch/actions/include_launch_description.py
    'IncludeLaunchDescription': signature(
        [('launch_description_source', 'subs')], ['launch_description_source'],
        {'launch_arguments': None, **ACTION}),
    # launch/launch/event_handlers/on_process_exit.py (BaseEventHandler takes no more
    # keywords that a launch file would pass)
    'OnProcessExit': signature(required=['on_exit'],
                               keywords={'target_action': None, 'on_exit': None}),
    # launch/launch/event_handlers/on_process_start.py
    'OnProcessStart': signature(required=['on_start'],
                                keywords={'target_action': None, 'on_start': None}),
    # launch/launch/launch_description_sources/python_launch_description_source.py
    'PythonLaunchDescriptionSource': signature([('launch_file_path', 'subs')],
                                               ['launch_file_path']),
    # launch/launch/conditions/if_condition.py: IfCondition(predicate_expression)
    'IfCondition': signature([('predicate_expression', 'subs')], ['predicate_expression']),
    # launch/launch/conditions/unless_condition.py: UnlessCondition(predicate_expression)
    'UnlessCondition': signature([('predicate_expression', 'subs')], ['predicate_expression']),
    # launch/launch/events/matchers.py: matches_action(target_action)
    'matches_action': signature([('target_action', None)], ['target_action']),
    # launch/launch/events/process/shutdown_process.py: ShutdownProcess(*, process_matcher)
    'ShutdownProcess': signature(required=['process_matcher'],
                                 keywords={'process_matcher': None}),
    # launch/launch/substitutions/launch_configuration.py
    'LaunchConfiguration': signature([('variable_name', 'subs')], ['variable_name'],
                                     {'default': None}),
    # launch/launch/substitutions/path_join_substitution.py: text and substitutions only
    'PathJoinSubstitution': signature([('substitutions', 'subs_list')], ['substitutions']),
    # launch/launch/substitutions/equals_substitution.py
    'EqualsSubstitution': signature([('left', None), ('right', None)], ['left', 'right']),
    # launch/launch/substitutions/python_expression.py
    'PythonExpression': signature([('expression', 'subs'), ('python_modules', 'subs')],
                                  ['expression']),
    # launch/launch/substitutions/this_launch_file_dir.py
    'ThisLaunchFileDir': signature(),
    # launch_ros/launch_ros/actions/node.py: Node(*, executable, package, name, namespace,
    # exec_name, parameters, remappings, ros_arguments, arguments, **kwargs) -> ExecuteProcess
    'Node': signature(required=['executable'], keywords={
        'executable': 'subs', 'package': 'subs', 'name': 'subs', 'namespace': 'subs',
        'exec_name': 'subs', 'parameters': None, 'remappings': None, 'ros_arguments': None,
        'arguments': None, **EXECUTE_PROCESS}),
    'get_package_share_directory': signature([('package_name', None)], ['package_name']),
}


def imported_names(tree):
    names = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module.split('.')[0] in (
                'launch', 'launch_ros', 'ament_index_python'):
            for alias in node.names:
                names[alias.asname or alias.name] = (node.module, alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                assert alias.name.split('.')[0] not in ('launch', 'launch_ros'), \
                    f'import {alias.name}: use from-imports of the exported names'
    return names


def is_list_literal(node):
    return isinstance(node, (ast.List, ast.Tuple, ast.ListComp, ast.Set, ast.Dict))


def check_substitutions(node, kind, where):
    """A SomeSubstitutionsType argument: text, a substitution or a flat list of those."""
    if kind is None:
        return []
    if is_list_literal(node):
        return [f'{where}: a nested list inside a substitution list (Jazzy accepts text and '
                f'substitutions only)'
                for item in getattr(node, 'elts', []) if is_list_literal(item)]
    if kind == 'subs_list':
        return [f'{where}: expected a list of text and substitutions']
    return []


def signature_errors(path):
    tree = ast.parse(path.read_text())
    names = imported_names(tree)
    errors = []
    for local, (module, name) in names.items():
        if name not in EXPORTS.get(module, ()):
            errors.append(f'{path.name}: {module} has no {name} in Jazzy')
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name)
                and call.func.id in names):
            continue
        name = names[call.func.id][1]
        where = f'{path.name}:{call.lineno} {name}'
        sig = SIGNATURES.get(name)
        if sig is None:
            errors.append(f'{where}: no Jazzy signature in this test; read it and add it')
            continue
        if any(isinstance(a, ast.Starred) for a in call.args) or any(
                kw.arg is None for kw in call.keywords):
            errors.append(f'{where}: *args / **kwargs cannot be checked')
            continue
        if len(call.args) > len(sig['positional']):
            errors.append(f'{where}: {len(call.args)} positional arguments, Jazzy takes '
                          f'{len(sig["positional"])}')
        given = dict(zip(sig['positional'], call.args))
        for kw in call.keywords:
            if kw.arg not in sig['kinds']:
                errors.append(f'{where}: unexpected keyword {kw.arg}=')
            elif kw.arg in given:
                errors.append(f'{where}: {kw.arg} given twice')
            given[kw.arg] = kw.value
        for missing in sig['required'] - set(given):
            errors.append(f'{where}: missing {missing}')
        for arg, value in given.items():
            errors += check_substitutions(value, sig['kinds'].get(arg), f'{where} {arg}')
    return errors


def calls(path, name):
    return [c for c in ast.walk(ast.parse(path.read_text())) if isinstance(c, ast.Call)
            and getattr(c.func, 'id', None) == name]


def kw(call, name):
    return next((k.value for k in call.keywords if k.arg == name), None)


def declared_arguments(path):
    return {ast.literal_eval(c.args[0]) if isinstance(c.args[0], ast.Constant) else
            ast.unparse(c.args[0]): c for c in calls(path, 'DeclareLaunchArgument')}


def console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return {ast.literal_eval(e).split('=')[0].strip() for e in value.elts}
    raise AssertionError('setup.py declares no console_scripts')


def test_launch_files_compile(tmp_path):
    assert {p.name for p in LAUNCH_FILES} >= {'lab_bench.launch.py', 'two_axes.launch.py'}
    for path in LAUNCH_FILES:
        py_compile.compile(str(path), cfile=str(tmp_path / 'launch.pyc'), doraise=True)
    assert "glob('launch/*.launch.py')" in (ROOT / 'setup.py').read_text()


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_file_uses_only_what_jazzy_accepts(path):
    assert signature_errors(path) == []


def test_the_check_finds_the_jazzy_path_join_failure(tmp_path):
    """The released file of the first round (a list inside PathJoinSubstitution) is refused."""
    bad = tmp_path / 'bad.launch.py'
    bad.write_text(
        'from launch.substitutions import LaunchConfiguration, PathJoinSubstitution\n'
        'from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription\n'
        "p = PathJoinSubstitution(['/config', [LaunchConfiguration('preset'), '.yaml']])\n"
        "DeclareLaunchArgument('x', default_value='a', descripton='typo')\n"
        "IncludeLaunchDescription('a.launch.py', ['b'])\n"
        "q = PathJoinSubstitution('/config')\n"
        'from launch.substitutions import ConcatSubstitution\n')
    errors = signature_errors(bad)
    assert any('PathJoinSubstitution substitutions: a nested list' in e for e in errors), errors
    assert any('unexpected keyword descripton=' in e for e in errors), errors
    assert any('2 positional arguments' in e for e in errors), errors
    assert any('expected a list of text and substitutions' in e for e in errors), errors
    assert any('no ConcatSubstitution in Jazzy' in e for e in errors), errors


def test_lab_bench_nodes_are_installed_executables_in_the_namespace_argument():
    nodes = calls(LAB_BENCH, 'Node')
    executables = {ast.literal_eval(kw(c, 'executable')) for c in nodes}
    assert executables == {'plant_node', 'valve_command_node', 'recorder_node'}
    assert executables <= console_scripts()
    assert {ast.literal_eval(kw(c, 'name')) for c in nodes} == {
        'plant', 'valve_command', 'recorder'}
    assert {ast.unparse(kw(c, 'namespace')) for c in nodes} == {'namespace'}
    assert "namespace = LaunchConfiguration('namespace')" in LAB_BENCH.read_text()


def defaults_of(args):
    return {name: kw(c, 'default_value') for name, c in args.items()}


def test_lab_bench_arguments_and_defaults():
    args = declared_arguments(LAB_BENCH)
    assert set(args) == {'namespace', 'preset', 'clock_mode', 'clock_owner', 'clock_followers',
                         'controller', 'stop_after', 'bag', 'end_with_program', 'repetitions',
                         'direction', 'thread_priority'}
    assert ast.literal_eval(defaults_of(args)['thread_priority']) == '50'
    assert ast.literal_eval(defaults_of(args)['controller']) == 'none'
    assert float(ast.literal_eval(defaults_of(args)['stop_after'])) == 0.0
    defaults = {name: kw(c, 'default_value') for name, c in args.items()}
    module = {n.targets[0].id: n.value.value for n in ast.parse(LAB_BENCH.read_text()).body
              if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)}
    assert module[defaults['namespace'].id] == 'hydraulic_axis'
    assert (ROOT / 'config' / f'{module[defaults["preset"].id]}.yaml').is_file()
    assert ast.literal_eval(defaults['clock_mode']) == 'realtime'
    assert ast.literal_eval(kw(args['clock_mode'], 'choices')) == ['realtime', 'simulated']
    assert ast.unparse(defaults['bag']) == 'default_bag_name()'
    for name, call in args.items():
        assert kw(call, 'description') is not None, name
    used = {ast.literal_eval(c.args[0]) for c in calls(LAB_BENCH, 'LaunchConfiguration')}
    assert used == set(args)


def test_default_bag_is_named_as_rosbag2_names_a_bag():
    """default_bag_name() run as written in the file: rosbag2_YYYY_MM_DD-HH_MM_SS."""
    text = LAB_BENCH.read_text()
    func = next(n for n in ast.parse(text).body
                if isinstance(n, ast.FunctionDef) and n.name == 'default_bag_name')
    scope = {'datetime': datetime}
    exec(compile(ast.Module([func], []), str(LAB_BENCH), 'exec'), scope)
    when = datetime.datetime(2026, 3, 4, 5, 6, 7, tzinfo=datetime.timezone.utc)
    assert scope['default_bag_name'](when) == 'rosbag2_2026_03_04-05_06_07'
    assert re.fullmatch(r'rosbag2_\d{4}_\d\d_\d\d-\d\d_\d\d_\d\d', scope['default_bag_name']())


def test_lab_bench_stops_the_plant_then_the_recorder_then_ends():
    """The valve node's exit stops the plant; the plant's exit stops the recorder (and a valve
    node still running), a failed plant ends everything; the recorder's exit ends the launch
    (with end_with_program:=false only a failed one: the including file ends it)."""
    tree = ast.parse(LAB_BENCH.read_text())
    node_vars = {n.targets[0].id for n in ast.walk(tree) if isinstance(n, ast.Assign)
                 and isinstance(n.value, ast.Call) and getattr(n.value.func, 'id', '') == 'Node'}
    assert node_vars == {'recorder', 'plant', 'valve'}
    handlers = {}
    for register in calls(LAB_BENCH, 'RegisterEventHandler'):
        handler = register.args[0]
        assert handler.func.id == 'OnProcessExit'
        condition = kw(register, 'condition')
        handlers.setdefault(kw(handler, 'target_action').id, []).append(
            (ast.unparse(condition) if condition is not None else None,
             ast.unparse(kw(handler, 'on_exit'))))
    assert set(handlers) == node_vars
    program = "IfCondition(LaunchConfiguration('end_with_program'))"
    assert handlers['valve'] == [(program, '[stop(plant)]')]
    [(condition, plant_exit)] = handlers['plant']
    assert condition is None and 'stop(recorder)' in plant_exit and 'stop(valve)' in plant_exit
    assert "Shutdown(reason='the plant failed')] if event.returncode" in plant_exit
    recorder = dict(handlers['recorder'])
    assert recorder[program] == "[Shutdown(reason='the recorder has exited')]"
    unless = "UnlessCondition(LaunchConfiguration('end_with_program'))"
    assert 'if event.returncode else None' in recorder[unless]
    stop = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == 'stop')
    assert 'ShutdownProcess(process_matcher=matches_action(action))' in ast.unparse(stop)
    # the valve program ends the launch; the recorder refuses an existing bag
    assert 'shutdown_when_done' in LAB_BENCH.read_text()
    assert "'overwrite': False" in LAB_BENCH.read_text()


def test_two_axes_includes_lab_bench_once_per_namespace_with_its_own_bag():
    include = calls(TWO_AXES, 'IncludeLaunchDescription')
    assert len(include) == 1  # in a loop over AXES
    assert "PathJoinSubstitution([ThisLaunchFileDir(), 'lab_bench.launch.py'])" in \
        TWO_AXES.read_text()
    passed = {ast.literal_eval(k.elts[0]) for k in kw(include[0], 'launch_arguments').elts}
    assert passed <= set(declared_arguments(LAB_BENCH))
    assert passed == {'namespace', 'preset', 'clock_mode', 'clock_owner', 'clock_followers', 'bag',
                      'end_with_program', 'repetitions', 'direction', 'thread_priority'}
    assert "('bag', [bag, '_', namespace])" in ast.unparse(include[0])
    # the launch ends when every axis's valve node has exited, not at the first
    assert "('end_with_program', 'false')" in ast.unparse(include[0])
    # the plants are stopped once every valve node has exited, the launch ends once every
    # recorder has (each axis's recorder is stopped by its own plant's exit, lab_bench)
    exits = [ast.unparse(c) for c in calls(TWO_AXES, 'OnProcessExit')]
    assert exits == ["OnProcessExit(target_action=executable('valve_command_node'), "
                     'on_exit=valve_exited)',
                     "OnProcessExit(target_action=executable('recorder_node'), "
                     'on_exit=recorder_exited)'], exits
    assert TWO_AXES.read_text().count('len(AXES)') >= 3
    # one axis after another: the plants in the order they started, the next one once the
    # recorder of the one before has exited
    assert [ast.unparse(kw(c, 'target_action')) for c in calls(TWO_AXES, 'OnProcessStart')] == [
        "executable('plant_node')"]
    stop_next = next(n for n in ast.walk(ast.parse(TWO_AXES.read_text()))
                     if isinstance(n, ast.FunctionDef) and n.name == 'stop_next_plant')
    assert 'ShutdownProcess(process_matcher=matches_action(plant))' in ast.unparse(stop_next)
    groups = calls(TWO_AXES, 'GroupAction')
    assert len(groups) == 1 and kw(groups[0], 'scoped') is None  # scoped=True by default
    module = {n.targets[0].id: ast.literal_eval(n.value) for n in ast.parse(
        TWO_AXES.read_text()).body if isinstance(n, ast.Assign) and n.targets[0].id == 'AXES'}
    assert len(set(module['AXES'])) == 2
