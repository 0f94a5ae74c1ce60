# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The package's executables as child processes in a private ROS domain.

``hydraulic-axis run`` starts its nodes with these, and :mod:`hydraulic_axis.testing`
re-exports them for topic-level tests::

    from hydraulic_axis.ros.processes import isolated_domain, NodeProcess

    with isolated_domain() as env:
        with NodeProcess('plant_node', env=env) as plant:
            ...

Every :func:`isolated_domain` gets its own ``ROS_DOMAIN_ID`` (reserved across processes on this
machine by ``domain_coordinator``) and discovery limited to localhost, so parallel runs never
see each other.
"""

import contextlib
import os
from pathlib import Path
import select
import shutil
import signal
import subprocess
import sys
import tempfile
from typing import Optional


ABORT_GRACE = 5.0   # [s] NodeProcess.stop: from SIGABRT (stacks written) to SIGKILL


@contextlib.contextmanager
def isolated_domain():
    """Reserve a free ROS domain ID; yield an environment dict for child processes.

    The current process's ``os.environ`` is switched to the same domain for the duration, so an
    rclpy context created inside the block talks to the children (call ``rclpy.init`` inside).
    """
    import domain_coordinator

    # domain_coordinator's generator catches OSError (TimeoutError among them) around its
    # yield and would retry instead of propagating: leave it always without an exception.
    reservation = domain_coordinator.domain_id()
    domain = reservation.__enter__()
    try:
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
    finally:
        reservation.__exit__(None, None, None)


def executable(name: str) -> str:
    """Path of one of the package's console scripts.

    The one installed with this copy of the package first: ``PREFIX/lib/hydraulic_axis/NAME``
    when the package is ``PREFIX/lib/pythonX.Y/site-packages/hydraulic_axis`` (``colcon build``;
    so ``colcon test`` runs the workspace's executables, not those of another installation).
    Then next to the running interpreter (a venv), then on PATH.
    """
    package = Path(__file__).resolve().parent
    for prefix in list(package.parents)[3:5]:   # PREFIX[/local]/lib/pythonX.Y/site-packages
        candidate = prefix / 'lib' / 'hydraulic_axis' / name
        if candidate.is_file():
            return str(candidate)
    candidate = Path(sys.executable).parent / name
    if candidate.exists():
        return str(candidate)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(
            f'executable {name!r} not found next to {sys.executable} or on PATH')
    return found


class NodeProcess:
    """One of the package's executables in a child process, its output kept in a log file.

    ``stop()`` sends SIGINT (as Ctrl-C would) and returns the exit status; a process that does
    not end within ``timeout`` gets SIGABRT, whose handler (``PYTHONFAULTHANDLER``, set for the
    child) writes every thread's Python stack into the log without needing the GIL, so the log
    says where it hung; it is killed if it still runs :data:`ABORT_GRACE` later.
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
        env = dict(os.environ if env is None else env)
        env.setdefault('PYTHONFAULTHANDLER', '1')
        self.process = subprocess.Popen(
            command, env=env, stdout=self._log, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL)
        self.returncode = None
        self._pidfd = None

    @property
    def pid(self) -> int:
        return self.process.pid

    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self, sig=signal.SIGINT, timeout=10.0) -> int:
        if self.process.poll() is None:
            self.process.send_signal(sig)
            if self.wait_exit(timeout) is None:
                self.process.send_signal(signal.SIGABRT)   # the stacks into the log
                if self.wait_exit(ABORT_GRACE) is None:
                    self.process.kill()
                self.process.wait()
        self.returncode = self.process.returncode
        self._log.close()
        if self._pidfd is not None:
            os.close(self._pidfd)
            self._pidfd = None
        return self.returncode

    def wait(self, timeout=None) -> int:
        """The exit status; raises ``subprocess.TimeoutExpired`` after ``timeout`` [s]."""
        if timeout is not None and self.wait_exit(timeout) is None:
            raise subprocess.TimeoutExpired(self.command, timeout)
        self.returncode = self.process.wait()
        return self.returncode

    def wait_exit(self, timeout) -> Optional[int]:
        """The exit status if the process ends within ``timeout`` [s], else None.

        Returns as soon as the process has ended: it waits on a pidfd (Linux), where
        ``Popen.wait(timeout)`` polls at intervals growing to 50 ms.
        """
        if self.process.poll() is not None:
            return self.process.returncode
        if self._pidfd is None and hasattr(os, 'pidfd_open'):
            try:
                self._pidfd = os.pidfd_open(self.process.pid)
            except OSError:   # no pidfd on this kernel: poll
                pass
        if self._pidfd is None:
            try:
                return self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                return None
        select.select([self._pidfd], [], [], timeout)
        return self.process.poll()

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text(errors='replace')

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
