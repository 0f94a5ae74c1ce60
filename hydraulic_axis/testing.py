"""Helpers for topic-level tests against the simulated axis (real processes, real DDS).

Users import this to test their own controllers against the plant::

    from hydraulic_axis.testing import isolated_domain, NodeProcess

    with isolated_domain() as env:
        with NodeProcess('plant_node', env=env) as plant:
            ...

Every test gets its own ``ROS_DOMAIN_ID`` (reserved across processes on this machine by
``domain_coordinator``) and discovery limited to localhost, so parallel runs never see each other.
"""

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


@contextlib.contextmanager
def isolated_domain():
    """Reserve a free ROS domain ID; yield an environment dict for child processes.

    The current process's ``os.environ`` is switched to the same domain for the duration, so an
    rclpy context created inside the block talks to the children (call ``rclpy.init`` inside).
    """
    import domain_coordinator

    with domain_coordinator.domain_id() as domain:
        saved = {k: os.environ.get(k) for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        env = dict(os.environ)
        env['PYTHONUNBUFFERED'] = '1'
        env['RCUTILS_COLORIZED_OUTPUT'] = '0'
        try:
            yield env
        finally:
            for key, value in saved.items():
                if value is None:
                    os.environ.pop(key, None)
                else:
                    os.environ[key] = value


def executable(name: str) -> str:
    """Path of one of the package's console scripts, next to the running interpreter first."""
    candidate = Path(sys.executable).parent / name
    if candidate.exists():
        return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f'executable {name!r} not found next to {sys.executable} or on PATH')
    return found


class NodeProcess:
    """One of the package's executables in a child process, its output kept in a log file.

    ``stop()`` sends SIGINT (as Ctrl-C would) and returns the exit status; a process that does
    not end within ``timeout`` is killed and the status is reported as such.
    """

    def __init__(self, name, ros_args=(), args=(), env=None, log_dir=None):
        self.name = name
        self._log_dir = Path(log_dir or tempfile.mkdtemp(prefix=f'{name}_'))
        self.log_path = self._log_dir / f'{name}.log'
        command = [executable(name), *args]
        if ros_args:
            command += ['--ros-args', *ros_args]
        self.command = command
        self._log = open(self.log_path, 'wb')
        self.process = subprocess.Popen(
            command, env=env, stdout=self._log, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL)
        self.returncode = None

    @property
    def pid(self) -> int:
        return self.process.pid

    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self, sig=signal.SIGINT, timeout=10.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(sig)
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.returncode = self.process.returncode
        self._log.close()
        return self.returncode

    def wait(self, timeout=None) -> int:
        self.returncode = self.process.wait(timeout)
        return self.returncode

    def output(self) -> str:
        self._log.flush()
        return self.log_path.read_text(errors='replace')

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def wait_for(predicate, timeout=10.0, interval=0.02, what='condition'):
    """Poll ``predicate()`` until it is true; raise TimeoutError naming ``what`` otherwise."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(interval)
    raise TimeoutError(f'timed out after {timeout} s waiting for {what}')
