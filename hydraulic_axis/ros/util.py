# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Small rclpy pieces the nodes share.

- Start-up and shutdown: :func:`rclpy_init` (with the package's Fast DDS profile),
  :func:`init_with_stop_event`, :func:`flush_publishers`, :func:`exit_if_teardown_hangs`,
  :func:`set_fifo_priority`, :func:`spin_until_shutdown`; the nodes' ``main``
  (:mod:`hydraulic_axis.ros.node_main`) puts them together.
- Subscriptions whose messages are taken by hand. At 1 kHz the executor's per-callback cost
  (Jazzy's rclpy rebuilds its wait set in Python at every wake) would dominate a node's CPU
  (doc/ros.md, "Where the time goes"). The plant, the valve node, the recorder
  and the test observer therefore put their hot subscriptions into a
  :class:`ManualCallbackGroup` — the executor never runs them — and take the queued messages
  themselves with ``subscription.handle.take_message(msg_type, raw)``, the call the executor
  itself makes (:class:`SubscriptionWaiter` blocks until one is there).
- :data:`WARN_PERIOD` and :class:`Throttled`: how often a node repeats a warning, decided
  before rclpy's logger is called (its own ``throttle_duration_sec`` is applied only after an
  expensive caller lookup, see :class:`Throttled`).
"""

import contextlib
from pathlib import Path
import threading
import time

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import ExternalShutdownException


class ManualCallbackGroup(CallbackGroup):
    """Callback group the executor never waits on: its messages are taken by hand."""

    def can_execute(self, entity):
        return False

    def beginning_execution(self, entity):
        return False

    def ending_execution(self, entity):
        pass


class SubscriptionWaiter:
    """Block (GIL released) until a subscription has a message, without an executor.

    ``subscriptions``: one subscription or several (None entries are left out); :meth:`wait`
    returns once any of them has one (the plant's clock owner waits on its command and its
    follower-report subscriptions at once). rclpy (Jazzy) has no public wait set; this uses the
    binding's ``WaitSet`` that rclpy's own executor uses, in one place.
    """

    def __init__(self, subscriptions, context):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        if not isinstance(subscriptions, (list, tuple)):
            subscriptions = (subscriptions,)
        self._handles = [sub.handle for sub in subscriptions if sub is not None]
        self._wait_set = _rclpy.WaitSet(len(self._handles), 0, 0, 0, 0, 0, context.handle)

    def wait(self, timeout):
        """True when a message is ready within ``timeout`` [s]."""
        handles = self._handles
        if len(handles) == 1:
            with handles[0]:
                return self._wait(timeout)
        with contextlib.ExitStack() as held:
            for handle in handles:
                held.enter_context(handle)
            return self._wait(timeout)

    def _wait(self, timeout):
        ws = self._wait_set
        ws.clear_entities()
        for handle in self._handles:
            ws.add_subscription(handle)
        ws.wait(int(timeout * 1e9))
        return bool(ws.get_ready_entities('subscription'))


#: [s] a repeated warning of a node is logged at most this often (per :class:`Throttled`)
WARN_PERIOD = 5.0


class Throttled:
    """One repeated log message, said at most once per ``period``; the rest counted.

    rclpy's own ``throttle_duration_sec`` is applied inside ``RcutilsLogger.log`` *after* it
    has found its caller's file, function and line (``inspect.getframeinfo``, which calls
    ``os.path.realpath`` and ``linecache.checkcache``: file-system calls on every call), so a
    throttled warning on a 1 kHz path costs more than a plant step each time it is merely
    considered (ros2/rclpy ``rclpy/impl/rcutils_logger.py``: ``CallerId`` is built before the
    ``LoggingFilter`` chain runs). Here the check is one clock read and a comparison; the
    logger is called, without rclpy's throttle, only when the message is due, and says how
    many like it were held back since the last one.

    ``text`` given to :meth:`__call__` may be a string or a function returning one (built only
    when the message is due).
    """

    def __init__(self, logger, level='warning', period=WARN_PERIOD):
        if level not in ('info', 'warning', 'error'):
            raise ValueError(f'Throttled: level {level!r}')
        self._logger, self._level = logger, level
        self._period_ns = int(period * 1e9)
        self._next_ns = 0
        self.held = 0   # messages held back since the last one said

    def restart(self):
        """Hold every message for one ``period`` from now, as if one had just been logged."""
        self._next_ns = time.monotonic_ns() + self._period_ns

    def __call__(self, text):
        """Log ``text`` if the last message is ``period`` old; True when it was logged."""
        now = time.monotonic_ns()
        if now < self._next_ns:
            self.held += 1
            return False
        self._next_ns = now + self._period_ns
        if callable(text):
            text = text()
        if self.held:
            text += (f' ({self.held} more like it in the last '
                     f'{self._period_ns * 1e-9:g} s not logged)')
            self.held = 0
        # one call site per severity: rclpy keeps its per-call-site state by file and line
        # and refuses a severity other than the first at a site
        if self._level == 'warning':
            self._logger.warning(text)
        elif self._level == 'error':
            self._logger.error(text)
        else:
            self._logger.info(text)
        return True


PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
FASTDDS_RMWS = ('rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')


def _user_profile():
    """True if a Fast DDS profile file other than the package's (or its copy without thread
    settings) is set."""
    import os

    from hydraulic_axis.paths import config_dir

    ours = str(config_dir() / 'fastdds_profile.xml')
    for name in PROFILE_VARIABLES:
        value = os.environ.get(name)
        if value and value != ours and not Path(value).name.startswith('hydraulic_axis_fastdds_'):
            return True
    return False


def use_dds_profile():
    """Give Fast DDS the package's profile (config/fastdds_profile.xml); its path, or None.

    Only when Fast DDS is the middleware and no profile file of the user's is set; call it
    before ``rclpy.init``. The profile shortens two periods that are 3 s by default: the
    writers' heartbeat (a node that stops publishing has its last messages acknowledged, and
    any lost one resent, within 0.1 s) and the participants' announcements (a process that
    missed the others' first announcements finds them within 0.5 s), and puts Fast DDS's event
    and reception threads at SCHED_FIFO 40 (MIDDLEWARE_FIFO_PRIORITY); where that is not
    permitted, a copy without the thread settings is used
    (:func:`profile_without_thread_settings`). Child processes inherit the variable.
    """
    import os

    from hydraulic_axis.paths import config_dir

    if os.environ.get('RMW_IMPLEMENTATION', FASTDDS_RMWS[0]) not in FASTDDS_RMWS or (
            _user_profile()):
        return None
    path = config_dir() / 'fastdds_profile.xml'
    if not path.is_file():
        return None
    if os.environ.get(PROFILE_VARIABLES[0]) != str(path) and not fifo_permitted():
        path = profile_without_thread_settings(path)
    os.environ[PROFILE_VARIABLES[0]] = str(path)
    return path


def rclpy_init(**kwargs):
    """``rclpy.init(**kwargs)`` after :func:`use_dds_profile`."""
    import rclpy

    use_dds_profile()
    rclpy.init(**kwargs)


def init_with_stop_event(args=None):
    """``rclpy.init`` without rclpy's signal handlers; SIGINT and SIGTERM set the returned Event.

    rclpy's handlers shut the context down at once; the nodes instead end their loops, drain,
    close files and log their statistics with a valid context, then exit with status 0.
    """
    from rclpy.signals import SignalHandlerOptions

    from hydraulic_axis import interrupts

    rclpy_init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    interrupts.handle(interrupts.STOP_SIGNALS, lambda signum, frame: stop.set())
    return stop


FLUSH_TIMEOUT = 5.0  # [s] > Fast DDS's 3 s heartbeat period, after which lost samples are resent


def flush_publishers(publishers, warn=None, timeout=FLUSH_TIMEOUT):
    """Wait until every reliable reader acknowledged what ``publishers`` sent; unacked topics.

    A process that exits right after its last publish (the valve node when its program is done,
    the plant on SIGINT, a replay at its end) would otherwise drop samples still in flight: a
    sample lost in transport (a reader's shared-memory or socket queue full on a loaded machine)
    is resent only when the writer's next periodic heartbeat (every 3 s in Fast DDS) brings the
    reader's negative acknowledgement, and only while the writer exists. Readers acknowledge
    only on a heartbeat too, so the wait normally lasts up to one heartbeat period (100 ms with
    :func:`use_dds_profile`). ``timeout`` [s] bounds the whole wait, so a reader that hangs
    cannot hold the exit up for long; ``warn(text)`` is told about topics left unacknowledged.
    """
    import time

    from rclpy.duration import Duration
    from rclpy.qos import ReliabilityPolicy

    deadline = time.monotonic() + timeout
    unacked = []
    for pub in publishers:
        if pub is None or pub.qos_profile.reliability != ReliabilityPolicy.RELIABLE:
            continue
        remaining = max(deadline - time.monotonic(), 0.0)
        if not pub.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9))):
            unacked.append(pub.topic_name)
    if unacked and warn is not None:
        warn('exiting with messages not acknowledged by every subscriber of '
             + ', '.join(unacked))
    return unacked


TEARDOWN_TIMEOUT = 5.0  # [s] for destroying the nodes and the DDS participant at exit
HARD_TEARDOWN_MARGIN = 2.0  # [s] after TEARDOWN_TIMEOUT: the watchdog that needs no GIL


class TeardownWatchdog:
    """What :func:`exit_if_teardown_hangs` armed; :meth:`cancel` once the teardown is done."""

    def __init__(self, timer, hard):
        self._timer, self._hard = timer, hard

    def cancel(self):
        import faulthandler

        self._timer.cancel()
        if self._hard:
            faulthandler.cancel_dump_traceback_later()


def exit_if_teardown_hangs(status, timeout=TEARDOWN_TIMEOUT, hard=False):
    """End the process with ``status`` if the rest of its shutdown takes over ``timeout`` [s].

    Call it once everything of value is done (bag closed, publishers flushed), before the
    nodes are destroyed. Fast DDS 2.14 can deadlock deleting a participant while one of its
    discovery threads handles the removal of a remote endpoint (two processes of one graph
    exiting at the same moment): the deleting thread spins in
    ``DomainParticipant::set_listener``, waiting for a listener call that waits for a mutex,
    for minutes. A daemon timer ends the process instead (the others drop its participant when
    its lease expires).

    The timer is a Python thread: it cannot run while the hung call holds the GIL, and rclpy
    holds it while it destroys a subscription, a publisher or a node (``Destroyable.destroy``
    calls rcl without releasing it), the very calls that block in Fast DDS. With
    ``hard``, :func:`faulthandler.dump_traceback_later` (a C thread that needs no GIL) ends the
    process :data:`HARD_TEARDOWN_MARGIN` later still: it writes ``Timeout (...)!`` and every
    thread's Python stack to stderr (where the teardown hung) and exits with status 1 (its
    only status). Cancel the returned :class:`TeardownWatchdog` once the teardown is done
    (:class:`hydraulic_axis.ros.node_main.NodeMain` does), so that neither fires in what follows.
    The hangs seen, and what each cost: doc/ros.md, "Where the time goes".
    """
    import faulthandler
    import os
    import sys

    def expire():
        sys.stderr.write(f'shutdown: the nodes and the DDS participant were not destroyed '
                         f'within {timeout:g} s; exiting with status {status} without them\n')
        sys.stderr.flush()
        os._exit(status)

    timer = threading.Timer(timeout, expire)
    timer.daemon = True
    timer.start()
    if hard:
        faulthandler.dump_traceback_later(timeout + HARD_TEARDOWN_MARGIN, exit=True)
    return TeardownWatchdog(timer, hard)


#: SCHED_FIFO priority the nodes' time-critical threads ask for by default (``thread_priority``;
#: ros2_control's controller_manager asks for the same)
DEFAULT_FIFO_PRIORITY = 50


def priority_param(thread, mode='real time'):
    """The ``thread_priority`` parameter of a node whose ``thread`` :func:`set_fifo_priority`
    gives SCHED_FIFO (one definition for the plant, the valve node and the controller)."""
    from hydraulic_axis.ros.parameters import NodeParam

    return NodeParam('thread_priority', int, DEFAULT_FIFO_PRIORITY, min=0, max=99, read_only=True,
                     description=(f'{mode}: SCHED_FIFO priority {thread} asks for (said once in '
                                  'the log whether it got it; it needs CAP_SYS_NICE or an rtprio '
                                  'limit), 0 = normal scheduling [-]'))


def set_fifo_priority(priority, logger=None, what='thread'):
    """SCHED_FIFO ``priority`` for the calling thread when > 0; True when it got it.

    Says once in ``logger`` (None: nothing) what the thread ``what`` runs with: SCHED_FIFO,
    normal scheduling because ``thread_priority`` is 0, or normal scheduling because the system
    refused (it needs CAP_SYS_NICE or an rtprio limit: ``ulimit -r``,
    /etc/security/limits.conf), as a warning rather than a failure. Threads the calling thread
    creates later start with normal scheduling (SCHED_RESET_ON_FORK).
    """
    import os

    if priority <= 0:
        if logger is not None:
            logger.info(f'{what}: normal scheduling (thread_priority 0)')
        return False
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO | getattr(os, 'SCHED_RESET_ON_FORK', 0),
                              os.sched_param(priority))
    except (OSError, AttributeError) as exc:
        if logger is not None:
            logger.warning(f'{what}: SCHED_FIFO priority {priority} not permitted ({exc}); '
                           'normal scheduling, so other processes can delay it (grant '
                           'CAP_SYS_NICE or an rtprio limit, or set thread_priority:=0 to ask '
                           'for none)')
        return False
    if logger is not None:
        logger.info(f'{what}: real-time scheduling, SCHED_FIFO priority {priority}')
    return True


#: SCHED_FIFO priority of the middleware's event and reception threads, as the package's Fast DDS
#: profile sets it (below the stepping threads' 50 and the executors' 49)
MIDDLEWARE_FIFO_PRIORITY = 40
#: the Fast DDS threads it is for: timed events, shared-memory and UDP reception
MIDDLEWARE_THREADS = ('dds.ev.', 'dds.udp.', 'dds.shm.')
#: the profile's elements that set thread scheduling
THREAD_SETTINGS = ('default_reception_threads', 'timed_events_thread')


def fifo_permitted(priority=MIDDLEWARE_FIFO_PRIORITY):
    """True if this process may run a thread at SCHED_FIFO ``priority`` (tried on the calling
    thread, which keeps its scheduling)."""
    import os

    try:
        policy = os.sched_getscheduler(0)
        param = os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError):
        return False
    try:
        os.sched_setscheduler(0, policy, param)
    except OSError:
        set_normal_scheduling()
    return True


def profile_without_thread_settings(path):
    """A copy of the Fast DDS profile ``path`` without its thread settings (THREAD_SETTINGS),
    in the temporary directory, named by its content (written atomically: processes that start
    together write the same file)."""
    import hashlib
    import os
    import tempfile
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    uri = root.tag[1:].partition('}')[0] if root.tag.startswith('{') else ''
    ET.register_namespace('', uri)
    settings = {f'{{{uri}}}{name}' if uri else name for name in THREAD_SETTINGS}
    for parent in root.iter():
        for child in list(parent):
            if child.tag in settings:
                parent.remove(child)
    data = ET.tostring(root, encoding='unicode')
    digest = hashlib.sha256(data.encode()).hexdigest()[:16]
    target = Path(tempfile.gettempdir()) / f'hydraulic_axis_fastdds_{digest}.xml'
    if not target.is_file() or target.read_text() != data:
        part = target.with_name(f'{target.name}.{os.getpid()}.part')
        part.write_text(data)
        os.replace(part, target)
    return target


def thread_scheduling(pid='self'):
    """{thread id: (name, SCHED_FIFO priority or 0 at other scheduling)} of process ``pid``
    (/proc; empty without it)."""
    import os

    out = {}
    try:
        tids = os.listdir(f'/proc/{pid}/task')
    except OSError:      # no /proc, or the process has ended
        return out
    for tid in tids:
        try:
            with open(f'/proc/{pid}/task/{tid}/stat') as f:
                stat = f.read()
        except OSError:
            continue
        # after the name: state is field 3 of stat(5); rt_priority 40 and policy 41
        fields = stat.rsplit(')', 1)[1].split()
        fifo = int(fields[38]) == os.SCHED_FIFO
        out[int(tid)] = (stat[stat.index('(') + 1:stat.rindex(')')],
                         int(fields[37]) if fifo else 0)
    return out


def middleware_threads(pid='self'):
    """{thread id: SCHED_FIFO priority, 0 at normal scheduling} of the Fast DDS event and
    reception threads (MIDDLEWARE_THREADS) of process ``pid``."""
    return {tid: priority for tid, (name, priority) in thread_scheduling(pid).items()
            if name.startswith(MIDDLEWARE_THREADS) and name != 'dds.shm.wdog'}


def middleware_scheduling(real_time, logger=None):
    """Say once in ``logger`` what the middleware's threads run with; with ``real_time``
    False (``thread_priority`` 0) put those the package's profile made SCHED_FIFO back to
    normal scheduling (a profile of the user's keeps its settings). Returns how many run at
    SCHED_FIFO."""
    import os

    threads = middleware_threads()
    if not real_time and not _user_profile():
        for tid, priority in threads.items():
            if priority:
                try:
                    os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
                except OSError:
                    pass
        threads = middleware_threads()
    fifo = sorted({p for p in threads.values() if p})
    count = sum(1 for p in threads.values() if p)
    if logger is not None and threads:
        if count:
            logger.info(f'middleware threads: SCHED_FIFO priority '
                        f'{", ".join(map(str, fifo))} ({count} of {len(threads)} Fast DDS event '
                        f'and reception threads)')
        elif real_time and not _user_profile():
            logger.info('middleware threads: normal scheduling (SCHED_FIFO not permitted)')
    return count


def set_normal_scheduling():
    """Back to normal scheduling (SCHED_OTHER) for the calling thread, as far as permitted."""
    import os

    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (OSError, AttributeError):
        pass


def set_timer_slack(ns=1):
    """Let the calling thread's sleeps end on time (Linux timer slack, default 50 us)."""
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(29, ctypes.c_ulong(ns), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def spin_until_shutdown(executor, stop, priority=0, logger=None):
    """Spin ``executor`` (in its own thread) until shutdown, then set the ``stop`` event;
    ``priority`` > 0: the thread asks for SCHED_FIFO first (:func:`set_fifo_priority`)."""
    if priority > 0:
        set_fifo_priority(priority, logger, 'executor thread')
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.set()
