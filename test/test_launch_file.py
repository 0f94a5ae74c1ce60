"""launch/lab_bench.launch.py: compiles and names only executables this package installs.

The launch package is not available here (no ROS installation), so the file is checked
statically: byte-compiled, every ``executable=`` is a console script of setup.py, every node
is in the namespace hydraulic_axis, and the preset it defaults to exists in config/.
"""

import ast
from pathlib import Path
import py_compile

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = ROOT / 'launch' / 'lab_bench.launch.py'


def console_scripts():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values):
                if isinstance(key, ast.Constant) and key.value == 'console_scripts':
                    return {ast.literal_eval(e).split('=')[0].strip() for e in value.elts}
    raise AssertionError('setup.py declares no console_scripts')


def node_calls():
    tree = ast.parse(LAUNCH.read_text())
    return [call for call in ast.walk(tree) if isinstance(call, ast.Call)
            and getattr(call.func, 'id', None) == 'Node']


def keyword(call, name, module):
    for kw in call.keywords:
        if kw.arg == name:
            if isinstance(kw.value, ast.Name):
                return module[kw.value.id]
            return ast.literal_eval(kw.value)
    return None


def constants():
    tree = ast.parse(LAUNCH.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
            out[node.targets[0].id] = node.value.value
    return out


def test_launch_file_compiles(tmp_path):
    py_compile.compile(str(LAUNCH), cfile=str(tmp_path / 'launch.pyc'), doraise=True)


def test_launch_file_names_installed_executables_in_the_namespace():
    module = constants()
    calls = node_calls()
    executables = {keyword(c, 'executable', module) for c in calls}
    assert executables == {'plant_node', 'valve_command_node', 'recorder_node'}
    assert executables <= console_scripts()
    assert {keyword(c, 'package', module) for c in calls} == {'hydraulic_axis'}
    assert {keyword(c, 'namespace', module) for c in calls} == {'hydraulic_axis'}
    assert {keyword(c, 'name', module) for c in calls} == {'plant', 'valve_command', 'recorder'}


def test_launch_file_loads_an_existing_preset_from_the_share_directory():
    text = LAUNCH.read_text()
    assert 'get_package_share_directory(PACKAGE)' in text
    tree = ast.parse(text)
    defaults = {ast.literal_eval(c.args[0]): ast.literal_eval(kw.value)
                for c in ast.walk(tree) if isinstance(c, ast.Call)
                and getattr(c.func, 'id', None) == 'DeclareLaunchArgument'
                for kw in c.keywords if kw.arg == 'default_value'}
    assert (ROOT / 'config' / f'{defaults["preset"]}.yaml').is_file()
    assert defaults['clock_mode'] in ('realtime', 'simulated')
    assert "glob('launch/*.launch.py')" in (ROOT / 'setup.py').read_text()
