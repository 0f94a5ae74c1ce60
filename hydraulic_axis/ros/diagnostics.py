# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Node health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``), once a second.

A small, dependency-free counterpart of the C++ ``diagnostic_updater``: a node registers one
or more tasks; every ``period`` (node clock, so simulated time under ``use_sim_time``) each
task fills a :class:`Status` with key/value pairs, and values given with thresholds raise the
status level to WARN or ERROR when they cross them. The array goes out on the absolute topic
``/diagnostics`` (as diagnostic_updater publishes it), the status names are
``'<node name>: <task name>'`` and ``hardware_id`` names the axis (its namespace)::

    from hydraulic_axis.ros.diagnostics import Diagnostics

    diag = Diagnostics(node)                       # 1 Hz timer on the node's clock
    def loop(status):
        status.value('steps per second', rate, warn_below=990.0, error_below=900.0)
        status.value('lateness p99', p99_us, unit='us', warn_above=500.0, error_above=1000.0)
        status.value('overruns', n_new, warn_above=0)
    diag.add('step loop', loop)

A node whose executor must not run a timer passes ``timer=False`` and calls
:meth:`Diagnostics.update` itself. The published level is the worst of the thresholds
crossed and of any explicit :meth:`Status.warn` / :meth:`Status.error`; the message lists
what crossed them (``'OK'`` when nothing did).
"""

import math
from typing import Callable, List, Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hydraulic_axis.ros.interface import DIAGNOSTICS

OK, WARN, ERROR, STALE = 0, 1, 2, 3   # DiagnosticStatus levels (the message's are bytes)
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}

QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                 reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


def histogram_percentile(hist, q):
    """Bin index below which a fraction ``q`` of the counts of ``hist`` lie (0 when empty).

    ``hist`` is a list of counts per bin; a rank beyond the counts falls in the last bin.
    """
    total = sum(hist)
    if total == 0:
        return 0
    rank = math.ceil(q * total)
    seen = 0
    for index, n in enumerate(hist):
        seen += n
        if seen >= rank:
            return index
    return len(hist) - 1


def _level_of(level) -> int:
    if isinstance(level, (bytes, bytearray)):
        return level[0]
    return int(level)


def _text(value) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return f'{value:.6g}' if math.isfinite(value) else str(value)
    return str(value)


class Status:
    """The key/value pairs and level of one task's report (filled by the task's callback)."""

    def __init__(self):
        self.level = OK
        self.values: List[KeyValue] = []
        self.reasons: List[str] = []

    def _raise(self, level, reason):
        if level > self.level:
            self.level = level
        self.reasons.append(reason)

    def warn(self, reason: str) -> None:
        """At least WARN, with ``reason`` in the message."""
        self._raise(WARN, reason)

    def error(self, reason: str) -> None:
        """ERROR, with ``reason`` in the message."""
        self._raise(ERROR, reason)

    def value(self, key: str, value, unit: str = '', warn_above=None, error_above=None,
              warn_below=None, error_below=None) -> None:
        """Add ``key`` = ``value`` (``unit`` appended to the key as ' [unit]').

        A number strictly above ``*_above`` or strictly below ``*_below`` raises the level;
        ERROR thresholds are checked first. A non-finite number is an ERROR.
        """
        label = f'{key} [{unit}]' if unit else key
        self.values.append(KeyValue(key=label, value=_text(value)))
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return
        if not math.isfinite(value):
            self.error(f'{key} is {value}')
            return
        shown = f'{_text(value)}{" " + unit if unit else ""}'
        if error_above is not None and value > error_above:
            self.error(f'{key} {shown} > {_text(error_above)}')
        elif error_below is not None and value < error_below:
            self.error(f'{key} {shown} < {_text(error_below)}')
        elif warn_above is not None and value > warn_above:
            self.warn(f'{key} {shown} > {_text(warn_above)}')
        elif warn_below is not None and value < warn_below:
            self.warn(f'{key} {shown} < {_text(warn_below)}')

    def message(self) -> str:
        return '; '.join(self.reasons) if self.reasons else 'OK'


class Diagnostics:
    """Publishes the reports of registered tasks on ``/diagnostics`` every ``period`` [s]."""

    def __init__(self, node, hardware_id: Optional[str] = None, period: float = 1.0,
                 timer: bool = True, topic: str = DIAGNOSTICS):
        self.node = node
        self.hardware_id = hardware_id if hardware_id is not None else \
            node.get_namespace().strip('/') or 'hydraulic_axis'
        self.period = period
        self._tasks = []
        self.publisher = node.create_publisher(DiagnosticArray, topic, QOS)
        self.timer = node.create_timer(period, self.update) if timer else None
        self.published = 0

    def add(self, name: str, callback: Callable[[Status], None],
            hardware_id: Optional[str] = None) -> None:
        """Register task ``name``: ``callback(status)`` fills its report at every update;
        ``hardware_id``: the task's own (default: the node's, see the constructor)."""
        self._tasks.append((name, callback, hardware_id or self.hardware_id))

    def statuses(self) -> List[DiagnosticStatus]:
        """Run every task now; their DiagnosticStatus messages (a failing task is an ERROR)."""
        out = []
        for name, callback, hardware_id in self._tasks:
            status = Status()
            try:
                callback(status)
            except Exception as exc:  # noqa: B902 - a broken task must not stop the others
                status.error(f'task failed: {exc!r}')
            out.append(DiagnosticStatus(
                level=bytes([status.level]), name=f'{self.node.get_name()}: {name}',
                message=status.message(), hardware_id=hardware_id,
                values=status.values))
        return out

    def update(self) -> DiagnosticArray:
        """Run every task and publish one DiagnosticArray stamped with the node clock."""
        msg = DiagnosticArray()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.status = self.statuses()
        self.publisher.publish(msg)
        self.published += 1
        return msg


def level(status: DiagnosticStatus) -> int:
    """The level of a received DiagnosticStatus as an int (0 OK, 1 WARN, 2 ERROR, 3 STALE)."""
    return _level_of(status.level)


def values(status: DiagnosticStatus) -> dict:
    """The key/value pairs of a DiagnosticStatus as a dict."""
    return {kv.key: kv.value for kv in status.values}
