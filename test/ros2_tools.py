# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ROS 2 Jazzy tools as a user runs them: a colcon workspace, ``source install/setup.bash``,
``ros2 launch`` / ``ros2 run`` / ``ros2 param`` / ``ros2 topic`` / ``ros2 service`` in bash.

Used by test/test_ros2_toolchain.py and bench/bench_launch.py. The tools come from a ROS 2
installation or, here, from the wheels that ``make ros-tools`` installs into the venv; where they
are missing, :func:`missing_tools` names them and the tests skip.
"""

import hashlib
import importlib.util
import json
import os
from pathlib import Path
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
VENV_BIN = Path(sys.executable).parent
MS = 1_000_000

# what the tests run: the executables and the Python packages behind `ros2 <verb>` and colcon
TOOL_EXECUTABLES = ('ros2', 'colcon')
TOOL_MODULES = ('ros2cli', 'ros2launch', 'ros2run', 'ros2param', 'ros2topic', 'ros2service',
                'ros2pkg', 'launch', 'launch_ros', 'colcon_bash', 'colcon_ros')


def tool(name):
    """Path of a tool: next to the running interpreter (the venv), else on PATH, else None."""
    candidate = VENV_BIN / name
    if candidate.exists():
        return str(candidate)
    return shutil.which(name)


def missing_tools():
    """The tools of :data:`TOOL_EXECUTABLES` / :data:`TOOL_MODULES` that are not installed."""
    missing = [name for name in TOOL_EXECUTABLES if tool(name) is None]
    for name in TOOL_MODULES:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    return missing


def skip_reason():
    """Why the tests that need the tools cannot run here ('' if they can)."""
    missing = missing_tools()
    if not missing:
        return ''
    return (f'ROS 2 Jazzy tools not installed ({", ".join(missing)} missing): `make ros-tools` '
            'installs them where ../shared/ros-tools exists; a Jazzy machine has them')


def user_env(env):
    """``env`` (from ``isolated_domain``) as a user's shell has it: the venv first on PATH (as
    ``source /opt/ros/jazzy/setup.bash`` puts ROS first), AMENT_PREFIX_PATH set to the venv if
    no ROS installation set it, and the ROS logs of the run in ``ROS_LOG_DIR`` when given."""
    env = dict(env)
    env['PATH'] = f'{VENV_BIN}{os.pathsep}{env.get("PATH", "")}'
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    if not env['AMENT_PREFIX_PATH']:
        env['AMENT_PREFIX_PATH'] = sys.prefix
    env['PYTHONUNBUFFERED'] = '1'
    env['RCUTILS_COLORIZED_OUTPUT'] = '0'
    return env


def tracked_files():
    """The files of this checkout (``git ls-files``), or None outside a git checkout."""
    out = subprocess.run(['git', 'ls-files'], cwd=ROOT, capture_output=True, text=True)
    if out.returncode != 0:
        return None
    return [line for line in out.stdout.splitlines() if line]


class Result(NamedTuple):
    returncode: int
    output: str
    wall_s: float
    leftover: bool   # a process of the command's group was still alive after it ended


class Workspace:
    """A colcon workspace ``root`` with this checkout in ``src/hydraulic_axis``."""

    def __init__(self, root):
        self.root = Path(root)
        self.launches = 0       # ros2 launch / ros2 run commands started in it so far
        self.build_s = None

    @property
    def install(self):
        return self.root / 'install'

    @property
    def share(self):
        return self.install / 'hydraulic_axis' / 'share' / 'hydraulic_axis'

    @classmethod
    def build(cls, root, env, timeout=600):
        """Copy the tracked files into ``root/src`` and ``colcon build`` as the README says."""
        files = tracked_files()
        if files is None:
            raise RuntimeError('not a git checkout: cannot tell which files to build')
        ws = cls(root)
        src = ws.root / 'src' / 'hydraulic_axis'
        for rel in files:
            target = src / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, target)
        start = time.monotonic()
        result = subprocess.run(
            [tool('colcon'), 'build', '--packages-select', 'hydraulic_axis'], cwd=ws.root,
            env=user_env(env), capture_output=True, text=True, timeout=timeout,
            stdin=subprocess.DEVNULL)
        ws.build_s = time.monotonic() - start
        if result.returncode != 0:
            raise RuntimeError(f'colcon build failed ({result.returncode}):\n'
                               f'{result.stdout}\n{result.stderr}')
        if not (ws.install / 'setup.bash').is_file():
            raise RuntimeError(f'colcon build wrote no {ws.install / "setup.bash"} '
                               '(colcon-bash missing?)')
        return ws

    def script(self, line, cwd):
        """The bash script of one user command: source the workspace, cd, run ``line``."""
        setup = shlex.quote(str(self.install / 'setup.bash'))
        return f'set +u\nsource {setup}\ncd {shlex.quote(str(cwd))}\nexec {line}\n'

    def run(self, line, cwd, env, timeout=180):
        """Run ``line`` to its end; its status, output (stdout and stderr) and wall time."""
        proc = self.start(line, cwd, env)
        return proc.finish(timeout)

    def start(self, line, cwd, env, on_line=None):
        """Start ``line`` in its own session (as a terminal does): :class:`UserCommand`."""
        if line.startswith(('ros2 launch', 'ros2 run')):
            self.launches += 1
        return UserCommand(['bash', '-c', self.script(line, cwd)], env=user_env(env),
                           cwd=cwd, on_line=on_line)


class UserCommand:
    """A command in bash in its own process group; ``interrupt()`` is Ctrl-C in its terminal
    (SIGINT to the whole group, as ``ros2 run`` and ``ros2 launch`` expect)."""

    def __init__(self, argv, env, cwd, on_line=None):
        import threading
        self.started = time.monotonic()
        self.process = subprocess.Popen(
            argv, env=env, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, start_new_session=True, text=True, errors='replace',
            bufsize=1)
        self.lines = []   # (time.time() when read, line)
        self._on_line = on_line
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.process.stdout:
            stamped = (time.time(), line.rstrip('\n'))
            self.lines.append(stamped)
            if self._on_line is not None:
                self._on_line(*stamped)

    @property
    def output(self):
        return '\n'.join(line for _, line in list(self.lines))

    def wait_for_output(self, pattern, timeout):
        """Wait until a line matches ``pattern``; return the match (TimeoutError otherwise)."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        seen = 0
        while time.monotonic() < deadline:
            lines = list(self.lines)
            for _, line in lines[seen:]:
                found = regex.search(line)
                if found:
                    return found
            seen = len(lines)
            if self.process.poll() is not None and not self._reader.is_alive():
                break
            time.sleep(0.05)
        raise TimeoutError(f'no line matching {pattern!r} within {timeout} s; output:\n'
                           f'{self.output}')

    def interrupt(self, timeout=20):
        """Ctrl-C: SIGINT to the process group; the status (-9 after SIGKILL past timeout)."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
        return self.finish(timeout)

    def finish(self, timeout):
        """Wait for the end (Ctrl-C at ``timeout``, SIGKILL 10 s later); a :class:`Result`."""
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self._signal_group(signal.SIGINT)
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self._signal_group(signal.SIGKILL)
                self.process.wait()
        wall = time.monotonic() - self.started
        self._reader.join(10)
        leftover = self._signal_group(0)
        self._signal_group(signal.SIGKILL)   # nothing of the command outlives it
        return Result(self.process.returncode, self.output, wall, leftover)

    def _signal_group(self, sig):
        """Send ``sig`` to the command's process group; False if the group is gone."""
        try:
            os.killpg(self.process.pid, sig)
        except (ProcessLookupError, PermissionError):
            return False
        return True


# --- what the nodes log -----------------------------------------------------------------------

def plant_steps(output):
    """Namespace -> number of steps from each plant's ``statistics: N steps`` line."""
    return {m.group(1): int(m.group(2)) for m in re.finditer(
        r'\[([\w.]+)\.plant\]: statistics: (\d+) steps', output)}


def commands_published(output):
    """Namespace -> commands published, from each valve node's ``done: N commands`` line."""
    return {m.group(1): int(m.group(2)) for m in re.finditer(
        r'\[([\w.]+)\.valve_command\]: done: (\d+) commands published', output)}


def programs(output):
    """Namespace -> (start [s, node clock], first edge, end [s, program time]) of each valve
    node's program."""
    found = {m.group(1): (float(m.group(2)), float(m.group(3))) for m in re.finditer(
        r'\[([\w.]+)\.valve_command\]: ValveProgram\(.*; edges ([\d.e+-]+) s -> .*; '
        r'end at ([\d.e+-]+) s;', output)}
    starts = {m.group(1): float(m.group(2)) for m in re.finditer(
        r'\[([\w.]+)\.valve_command\]: program started at t = ([\d.]+) s', output)}
    return {ns: (starts[ns], *found[ns]) for ns in starts if ns in found}


def bags_closed(output):
    """Namespace -> bag directory of each recorder's ``bag closed: DIR,`` line."""
    return {m.group(1): m.group(2) for m in re.finditer(
        r'\[([\w.]+)\.recorder\]: bag closed: (\S+),', output)}


def log_stamp(line):
    """The rcutils time stamp [s, system clock] of a node's log line, or None."""
    found = re.search(r'\] \[(\d+\.\d+)\] \[', line)
    return float(found.group(1)) if found else None


# --- the bags -----------------------------------------------------------------------------------

STAMPED_TYPES = ('sensor_msgs/msg/JointState', 'sensor_msgs/msg/FluidPressure')


def bag_counts(path, namespace):
    """Topic (relative to ``namespace``) -> message count of the bag at ``path``."""
    from hydraulic_axis.bag import open_bag
    prefix = f'/{namespace}/'
    return {name[len(prefix):]: info.count for name, info in open_bag(path).topics.items()
            if name.startswith(prefix)}


def check_bag(path, namespace, steps=None, commands=None, program=None, joined_late=False,
              said=False):
    """Assert that the bag at ``path`` is complete and lossless; its counts per topic.

    Always: every file finished and metadata.yaml written, the recorder's loss account of the
    namespace's topics empty (leading losses included),
    each stamped per-step output of the plant on an unbroken 1 ms grid, every valve command in
    it (``commands``: the valve node's count). ``steps`` (the plant's count, simulated clock):
    each per-step output from step 0 (stamp 0) with one message per step (``valve_state``: every
    step but the last). ``program`` = (start, first edge, end) [s] (real time, from
    :func:`programs`): each stamped output spans the program from its first valve edge to its
    end (the rest before the first edge may begin before the recorder subscribed).
    ``joined_late``: messages missed before the first one received are not judged (a recorder
    that subscribed after the plant had started). ``said``: losses are allowed where the loss
    account names exactly the steps missing between the stamps (a real-time run on a loaded
    machine can lose samples in transport; it must say so).
    """
    import numpy as np

    from hydraulic_axis.bag import open_bag
    from hydraulic_axis.bag.losses import header_stamps

    bag = open_bag(path)
    assert bag.complete, (path, bag.notes)
    prefix = f'/{namespace}/'
    # the outputs and the commands; /clock (transient local, depth 1) may lose one to a passive
    # reader and is not judged (doc/ros.md, "The simulated clock without loss")
    account = bag.losses().subset([name for name in bag.topics if name.startswith(prefix)])
    if said:
        pass      # judged per topic below: what the account says is what the stamps show
    elif joined_late:   # a recorder started by hand beside a running plant: nothing lost after
        assert all(t.lost == t.leading and t.middleware_lost == 0  # its first message
                   for t in account.topics.values()), (path, account.describe())
    else:
        assert account.total == 0, (path, account.describe())
    topics = {name[len(prefix):]: info for name, info in bag.topics.items()
              if name.startswith(prefix)}
    for name in ('joint_states', 'pressure_a', 'pressure_b', 'flow_a', 'flow_b', 'valve_state',
                 'valve_command'):
        assert name in topics, (path, name, sorted(topics))
    counts = {name: info.count for name, info in topics.items()}
    if commands is not None:
        assert counts['valve_command'] == commands, (path, counts)
    # each plant's step-loop account, published once as it stops (doc/ros.md, "Real time and
    # overload"), and copied into the bag's custom_data
    assert counts.get('step_statistics') == 1, (path, counts)
    assert f'/{namespace}/step_statistics' in json.loads(
        bag.custom_data['hydraulic_axis.step_statistics']), (path, bag.custom_data)
    for name, info in topics.items():
        if name in ('valve_command', 'step_statistics'):
            continue
        expected = None if steps is None else steps - (name == 'valve_state')
        if info.type in STAMPED_TYPES:
            stamps = header_stamps(bag.read_topic(prefix + name).data)
            assert len(stamps) == info.count > 0, (path, name)
            gaps = np.flatnonzero(np.diff(stamps) != MS)
            if said:
                missing = int(np.sum(np.diff(stamps)[gaps] // MS - 1))
                said_lost = account.topics[prefix + name]
                assert not said_lost.grid or (
                    said_lost.grid_lost - said_lost.leading_grid == missing), (
                    path, name, missing, account.describe())
                continue
            assert gaps.size == 0, (path, name, [(int(stamps[i]), int(stamps[i + 1]))
                                                 for i in gaps[:5]])
            if expected is not None:
                assert (int(stamps[0]), info.count) == (0, expected), (path, name, counts)
            if program is not None:
                start, edge, end = program
                late = (stamps[0] - (start + edge) * 1e9) / MS
                assert late <= 0, (f'{path}: {name} starts {late:.1f} ms after the first '
                                   f'edge of the valve program (at stamp {start + edge:.3f} s)')
                early = ((start + end) * 1e9 - stamps[-1]) / MS
                assert early <= 0, f'{path}: {name} ends {early:.1f} ms before the program'
        elif expected is not None:
            assert info.count == expected, (path, name, counts)
    return counts


def snapshot(directory):
    """Relative path -> (size, sha256) of every file under ``directory``."""
    out = {}
    for path in sorted(Path(directory).rglob('*')):
        if path.is_file():
            out[str(path.relative_to(directory))] = (
                path.stat().st_size, hashlib.sha256(path.read_bytes()).hexdigest())
    return out
