# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Every shell command of README.md and doc/*.md, run as written (issue 29, "What to build" 3).

The commands are taken from the pages themselves: fenced blocks marked ``sh`` / ``bash`` (and
unmarked ones whose every line is a command), and indented code blocks that start with one;
backslash continuations joined, comments dropped. :data:`RULES` says for each command how it
ends, as its page says: ``End`` (runs to its end with the documented status), ``CtrlC`` (runs until
Ctrl-C: started, interrupted once it says it is up, exit status 0; its page section must say it
runs until Ctrl-C) or ``Aside`` (not run, and why: other machines, a ROS installation's C++
packages, a placeholder). Every command must match exactly one rule and every rule a command, so
a command added or changed in a doc fails :func:`test_every_doc_command_has_a_rule` until it is
classified, and a command that stops working fails its session's test.

The commands of one doc block run together, in order, as one user does in several terminals
(``session``: alternatives in one block run apart), in a ROS domain of their own, in bash with
the colcon workspace of this checkout sourced (as after ``source install/setup.bash``): the
``.venv/bin`` and ``make`` commands in the repository, the workspace commands in the
workspace, the rest in a fresh directory holding copies of ``config/`` and ``doc/`` (the fits
write into ``doc/fit/...``: a copy, never the repository's).
"""

import fcntl
import os
from pathlib import Path
import re
import shlex
import shutil
from typing import NamedTuple, Tuple

import pytest

from hydraulic_axis.testing import isolated_domain
from ros2_tools import skip_reason, user_env, UserCommand, Workspace

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / 'README.md', *sorted((ROOT / 'doc').glob('*.md'))]
SHELL = {'sh', 'bash', 'shell', 'console'}
COMMANDS = ('hydraulic-axis ', 'ros2 ', 'make ', '.venv/', 'dask ', 'python ', 'colcon ',
            'source ', 'pip ', 'mkdir ', 'plant_node', 'plant_with_recorder', 'recorder_node',
            'valve_command_node', 'position_controller_node')
UP = 240      # [s] a node up (a cold start compiles the model kernels)
END = 1800    # [s] the longest documented command (a sweep) to its end


class Command(NamedTuple):
    page: str        # relative to the repository
    line: int        # its first line in the page
    block: int       # the first line of its block
    text: str


def strip_comment(line):
    """``line`` without a ``# comment`` outside quotes."""
    quote = None
    for i, c in enumerate(line):
        if quote:
            quote = None if c == quote else quote
        elif c in '"\'':
            quote = c
        elif c == '#' and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


def blocks(text):
    """(first line number, lines) of every shell block of a markdown page."""
    lines = text.split('\n')
    found, i = [], 0
    while i < len(lines):
        fence = re.match(r'^(\s*)```(\w*)\s*$', lines[i])
        if fence:
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith('```'):
                j += 1
            body = [line[len(fence.group(1)):] for line in lines[i + 1:j]]
            words = [line.strip() for line in body if line.strip()]
            if fence.group(2) in SHELL or (not fence.group(2) and words and all(
                    w.startswith((*COMMANDS, '[', '#')) for w in words)):
                found.append((i + 2, body))
            i = j + 1
        elif (lines[i].startswith('    ') and lines[i].strip().startswith(COMMANDS)
              and (i == 0 or not lines[i - 1].strip())):
            j = i
            while j < len(lines) and (lines[j].startswith('    ') or not lines[j].strip()):
                j += 1
            found.append((i + 1, [line[4:] for line in lines[i:j]]))
            i = j
        else:
            i += 1
    return found


def doc_commands():
    """Every command of README.md and doc/*.md (:class:`Command`), in page order."""
    out = []
    for page in PAGES:
        rel = str(page.relative_to(ROOT))
        for start, body in blocks(page.read_text()):
            text, first = '', None
            for k, raw in enumerate(body):
                line = strip_comment(raw).strip()
                if not line:
                    continue
                if text and not text.endswith(' ') and line.startswith('['):
                    text += ' '   # a synopsis continued without a backslash
                elif not text:
                    first = start + k
                if line.endswith('\\'):
                    text += line[:-1].rstrip() + ' '
                    continue
                if out and not text and line.startswith('[') and out[-1].block == start:
                    prev = out.pop()
                    out.append(prev._replace(text=f'{prev.text} {line}'))
                    continue
                out.append(Command(rel, first, start, ' '.join((text + line).split())))
                text = ''
    return out


# --- how each command ends ---------------------------------------------------------------------

class End(NamedTuple):
    status: Tuple[int, ...] = (0,)
    cwd: str = 'tmp'          # tmp (copies of config/ and doc/), repo, ws
    expect: str = ''          # a regex its output must match


class CtrlC(NamedTuple):
    up: str                   # a regex of its output once it is up
    cwd: str = 'tmp'


class Aside(NamedTuple):
    reason: str


class Rule(NamedTuple):
    page: str
    pattern: str              # matches the whole command (re.fullmatch)
    how: object
    session: str = ''         # commands of one block with different sessions run apart
    context: str = ''         # a regex some other command of the block matches ('!': none)


SYNOPSIS = Aside('a synopsis (placeholders in capitals, [optional] parts), not a command; '
                 'its subcommand is run by the commands below or by its tests')
CLUSTER = Aside('needs a Dask cluster on other hosts (10.0.0.5 ...); test/test_cluster.py runs '
                'fit and sweep on a local scheduler and workers instead')
ROS2_CONTROL = Aside('ros2_control / robot_state_publisher / control_msgs: C++ packages of a '
                     'ROS installation, not installable here (no wheels); '
                     'test/test_ros2_control_example.py checks the files they are given')
RIG_LOG = Aside("needs the user's measurement rig_log.csv (a logger file of one's own, not in "
                'the repository); test/test_fit.py fits logger CSVs')
NODE_UP = r'plant ready'

RULES = [
    Rule('doc/release.md', r'colcon (build|test --packages-select hydraulic_axis .*|test-result '
                           r'--verbose)', Aside('run as written, in a fresh colcon workspace, by '
                                                'test/test_colcon_test.py')),
    Rule('README.md', r'make run', End((0, 1), cwd='repo', expect=r'make run: done')),
    Rule('README.md', r'make test', Aside('the whole suite, this test included (it would run '
                                          'itself); the lead and CI run it')),
    Rule('doc/cluster.md', r'(hydraulic-axis|dask) .*10\.0\.0\.5.*', CLUSTER),
    Rule('doc/comparison.md', r'hydraulic-axis compare SIM .*', SYNOPSIS),
    Rule('doc/model.md', r'hydraulic-axis simulate \[.*', SYNOPSIS),
    # two axes on one pump: each slower together than alone, by the factor the table gives
    Rule('doc/model.md', r'hydraulic-axis simulate --axes config/axes_lab_rig\.yaml .*',
         End(expect=r'axis_2 +[\d.]+s +[\d.]+s +[\d.]+s +1\.\d\dx')),
    Rule('README.md', r'hydraulic-axis simulate --axes config/axes_lab_rig\.yaml.*',
         End(expect=r'axis_2 +[\d.]+s +[\d.]+s +[\d.]+s +1\.\d\dx')),
    Rule('doc/ros.md', r'hydraulic-axis (run|info|reindex|replay) (\[|BAG).*', SYNOPSIS),
    Rule('doc/ros.md', r"make run RUN_ARGS='--clock simulated'",
         End((0, 1), cwd='repo', expect=r'make run: done')),
    Rule('doc/fit.md', r'hydraulic-axis fit --measurement rig_log\.csv .*', RIG_LOG),
    # fit: 1 is a documented outcome (not converged, a feature outside, s^2 > 2), not a failure
    Rule('doc/fit.md', r'hydraulic-axis fit (?!--measurement rig_log).*', End((0, 1))),
    Rule('doc/fit.md', r'hydraulic-axis sweep .*', End()),
    # doc/ros.md, "Build and run with colcon"
    Rule('doc/ros.md', r'source /opt/ros/jazzy/setup\.bash',
         Aside('no ROS installation here: the tools come from the venv (make ros-tools), and '
               "every command runs with the test workspace's install/setup.bash sourced")),
    Rule('doc/ros.md', r'mkdir -p ~/ws/src .*git clone <this repository>.*',
         Aside('a placeholder (<this repository>) and the network; the test workspace is this '
               'checkout copied into src/ (ros2_tools.Workspace.build)')),
    Rule('doc/ros.md', r'pip install mcap==.*',
         Aside("installs into the user's Python; the venv has these, pinned in "
               'requirements.txt')),
    Rule('doc/ros.md', r'colcon build --packages-select hydraulic_axis && source '
                       r'install/setup\.bash', End(cwd='ws')),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis plant_node .*--params-file install/.*',
         CtrlC(NODE_UP, cwd='ws')),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis valve_command_node --ros-args -r '
                       r'__ns:=/hydraulic_axis', CtrlC(r'ValveProgram\(', cwd='ws')),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis recorder_node .*-p output:=my_bag',
         CtrlC(r'recording into', cwd='ws')),
    Rule('doc/ros.md', r'ros2 bag info my_bag && ros2 bag play my_bag',
         Aside('rosbag2 (ros2 bag) is a C++ package of a ROS installation, not installable here '
               '(no wheel); test/test_bag_writer.py checks the bags against its format')),
    # doc/ros.md, from the venv
    Rule('doc/ros.md', r'\.venv/bin/plant_node .*--params-file config/paper_simulation\.yaml',
         CtrlC(NODE_UP, cwd='repo'), session='realtime'),
    Rule('doc/ros.md', r'\.venv/bin/valve_command_node --ros-args -r __ns:=/hydraulic_axis',
         CtrlC(r'ValveProgram\(', cwd='repo'), session='realtime'),
    Rule('doc/ros.md', r'\.venv/bin/plant_node .*-p clock_mode:=simulated',
         CtrlC(NODE_UP, cwd='repo'), session='simulated'),
    Rule('doc/ros.md', r'\.venv/bin/valve_command_node .*-p shutdown_when_done:=true',
         End(cwd='repo', expect=r'program ended'), session='simulated'),
    # doc/ros.md, launch files and recording
    Rule('doc/ros.md', r'ros2 launch hydraulic_axis (lab_bench|two_axes|axes)\.launch\.py'
                       r'( \S+:=\S+)*', End(expect=r'bag closed')),
    Rule('README.md', r'ros2 launch hydraulic_axis axes\.launch\.py( \S+:=\S+)*',
         End(expect=r'bag closed')),
    Rule('doc/ros.md', r'ros2 launch hydraulic_axis lab_bench\.launch\.py -s',
         End(expect=r"'stop_after':")),
    Rule('doc/ros.md', r'recorder_node --ros-args -r __ns:=/hydraulic_axis -p output:=runs/my_bag',
         CtrlC(r'recording into')),
    Rule('doc/ros.md', r'plant_with_recorder --ros-args .* --params-file my_params\.yaml',
         CtrlC(NODE_UP)),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis plant_node --ros-args -r __ns:=/axis2 .*',
         CtrlC(NODE_UP)),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis plant_node --ros-args -r __ns:=/axis1 .*',
         CtrlC(NODE_UP)),
    Rule('doc/ros.md', r'ros2 run hydraulic_axis valve_command_node --ros-args -r __ns:=/axis\d '
                       r'-p use_sim_time:=true', CtrlC(r'program started')),
    # doc/servo.md
    Rule('doc/servo.md', r'ros2 run hydraulic_axis plant_node --ros-args -r '
                         r'__ns:=/hydraulic_axis', CtrlC(NODE_UP), context='!controller_manager'),
    Rule('doc/servo.md', r'ros2 run hydraulic_axis position_controller_node --ros-args -r '
                         r'__ns:=/hydraulic_axis', CtrlC(r'position controller ready'),
         context='!controller_manager'),
    Rule('doc/servo.md', r'ros2 run hydraulic_axis (plant_node|position_controller_node) .*',
         Aside('the first two commands of the ros2_control example (the rest needs '
               'ros2_control); the same commands run above, with a joint_commands reference'),
         context='controller_manager'),
    Rule('doc/servo.md', r'ros2 topic pub --once /hydraulic_axis/joint_commands .*', End(),
         context='position_controller_node'),
    Rule('doc/servo.md', r'ros2 topic pub --once /hydraulic_axis/joint_commands .*',
         Aside('the reference of the block below (plant and position controller), run there: '
               'alone, ros2 topic pub --once waits for a subscriber'), context='!ros2 run'),
    Rule('doc/servo.md', r'ros2 run hydraulic_axis plant_with_recorder .*-p output:=servo_bag',
         CtrlC(NODE_UP), session='plant_with_recorder'),
    Rule('doc/servo.md', r'ros2 launch hydraulic_axis lab_bench\.launch\.py clock_mode:=simulated '
                         r'controller:=position_controller',
         CtrlC(r'recording /hydraulic_axis/joint_states'), session='launch'),
    Rule('doc/servo.md', r'hydraulic-axis servo', End(), session='servo'),
    Rule('doc/servo.md', r'ros2 (run (robot_state_publisher|controller_manager)|action) .*',
         ROS2_CONTROL),
]

#: absolute paths some commands write (bag:=/tmp/...): removed before and after, one run at a time
FIXED_PATHS = ('/tmp/lab_rig_run', '/tmp/two_axes_left', '/tmp/two_axes_right')


def in_context(rule, command, commands):
    if not rule.context:
        return True
    pattern = rule.context.lstrip('!')
    found = any(re.search(pattern, c.text) for c in commands
                if c.page == command.page and c.block == command.block and c != command)
    return found != rule.context.startswith('!')


def rule_of(command, commands=None):
    """The rules that match ``command`` (one of ``commands``, by default the docs')."""
    commands = doc_commands() if commands is None else commands
    return [r for r in RULES if r.page == command.page and re.fullmatch(r.pattern, command.text)
            and in_context(r, command, commands)]


def sessions():
    """(id, [(command, rule)]) of every session with a command to run, in page order."""
    groups = {}
    commands = doc_commands()
    for command in commands:
        rules = rule_of(command, commands)
        if len(rules) != 1 or isinstance(rules[0].how, Aside):
            continue
        key = (command.page, command.block, rules[0].session)
        groups.setdefault(key, []).append((command, rules[0]))
    return [(f'{page}:{block}' + (f'-{session}' if session else ''), members)
            for (page, block, session), members in groups.items()]


def test_every_doc_command_has_a_rule():
    commands = doc_commands()
    assert len(commands) > 40, commands
    unmatched = [c for c in commands if len(rule_of(c, commands)) != 1]
    assert not unmatched, 'commands without exactly one rule in RULES:\n' + '\n'.join(
        f'{c.page}:{c.line}: {c.text} ({len(rule_of(c, commands))} rules)' for c in unmatched)
    used = {id(rule_of(c, commands)[0]) for c in commands}
    stale = [r for r in RULES if id(r) not in used]
    assert not stale, f'rules that match no command any more: {stale}'


def section_of(page, line):
    """The text of the page's section (between two headings) around line ``line``."""
    lines = (ROOT / page).read_text().split('\n')
    headings, fenced = [], False
    for k, text in enumerate(lines):
        if text.strip().startswith('```'):
            fenced = not fenced
        elif not fenced and re.match(r'#+ ', text):
            headings.append(k)
    start = max([k for k in headings if k < line], default=0)
    end = min([k for k in headings if k >= line], default=len(lines))
    return '\n'.join(lines[start:end])


def test_a_command_that_runs_until_ctrl_c_says_so():
    silent = []
    commands = doc_commands()
    for command in commands:
        rules = rule_of(command, commands)
        if len(rules) == 1 and isinstance(rules[0].how, CtrlC):
            text = re.sub(r'```.*?```', '', section_of(command.page, command.line), flags=re.S)
            if not re.search(r'until Ctrl-C', text):
                silent.append(f'{command.page}:{command.line}: {command.text}')
    assert not silent, ('these commands run until Ctrl-C, and their section does not say '
                        'so:\n' + '\n'.join(silent))


# --- running them ------------------------------------------------------------------------------

SKIP = skip_reason()


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if SKIP:
        pytest.skip(SKIP)
    return Workspace.build(tmp_path_factory.mktemp('ws'), os.environ)


def start(ws, line, cwd, env):
    """``line`` in bash, the workspace sourced, in ``cwd``: a :class:`UserCommand`."""
    setup = shlex.quote(str(ws.install / 'setup.bash'))
    script = f'set +u\nsource {setup}\ncd {shlex.quote(str(cwd))}\n{line}\n'
    return UserCommand(['bash', '-c', script], env=user_env(env), cwd=cwd)


def prepare(tmp_path):
    """The directory of the ``tmp`` commands: copies of config/ and doc/, and the files of
    one's own that the pages name (``my_params.yaml``, ``my_problem.yaml``)."""
    shutil.copytree(ROOT / 'config', tmp_path / 'config')
    shutil.copytree(ROOT / 'doc', tmp_path / 'doc')
    shutil.copy(ROOT / 'config' / 'paper_simulation.yaml', tmp_path / 'my_params.yaml')
    problem = (ROOT / 'doc' / 'fit' / 'lab_rig_problem.yaml').read_text()
    (tmp_path / 'my_problem.yaml').write_text(
        problem.replace('../../config/', 'config/'))
    return tmp_path


def remove_fixed_paths():
    for path in FIXED_PATHS:
        shutil.rmtree(path, ignore_errors=True)


@pytest.mark.slow
@pytest.mark.parametrize('members', [m for _, m in sessions()], ids=[s for s, _ in sessions()])
def test_doc_commands_as_written(members, workspace, tmp_path):
    cwds = {'tmp': prepare(tmp_path), 'repo': ROOT, 'ws': workspace.root}
    with open('/tmp/hydraulic_axis_doc_commands.lock', 'w') as lock, isolated_domain() as env:
        fcntl.flock(lock, fcntl.LOCK_EX)   # FIXED_PATHS: one session at a time on this machine
        remove_fixed_paths()
        running = []
        try:
            for command, rule in members:
                where = f'{command.page}:{command.line}: {command.text}'
                how = rule.how
                proc = start(workspace, command.text, cwds[how.cwd], env)
                if isinstance(how, CtrlC):
                    proc.wait_for_output(how.up, UP)
                    running.append((where, proc))
                    continue
                result = proc.finish(END)
                assert result.returncode in how.status, f'{where}\n{result.output}'
                assert 'Traceback' not in result.output, f'{where}\n{result.output}'
                if how.expect:
                    assert re.search(how.expect, result.output), f'{where}\n{result.output}'
        finally:
            results = [(where, proc.interrupt(timeout=60)) for where, proc in reversed(running)]
            remove_fixed_paths()
    for where, result in results:
        assert result.returncode == 0, f'{where}: Ctrl-C gave status {result.returncode}\n' \
                                       f'{result.output}'
        assert not result.leftover, f'{where}: a process outlived Ctrl-C\n{result.output}'
        assert 'Traceback' not in result.output, f'{where}\n{result.output}'
