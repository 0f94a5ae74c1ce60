# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The recorder's parameters: their declarations and :class:`RecorderOptions`, one frozen record.

As rosbag2's record options: the node reads its parameters once, at construction, into a
:class:`RecorderOptions` (every parameter is read-only) and works from that record only.
"""

import dataclasses
import datetime
import functools
import re

from hydraulic_axis.errors import UserError
from hydraulic_axis.ros import parameters
from hydraulic_axis.ros.interface import GRID_TOPICS
from hydraulic_axis.ros.parameters import NodeParam

COMPRESSIONS = ('zstd', 'lz4', 'none')

PARAMETERS = (
    NodeParam('output', str, '', read_only=True, description=(
        'bag directory to create (files <name>_<index>.mcap and metadata.yaml inside); an '
        'existing bag is refused unless overwrite is true; empty: '
        'rosbag2_YYYY_MM_DD-HH_MM_SS (local time, _1, _2, ... appended if taken)')),
    NodeParam('overwrite', bool, False, read_only=True, description=(
        'replace an existing bag in output: the new bag is written next to it and replaces it '
        'once complete')),
    NodeParam('topics', list, None, read_only=True, description=(
        'topics to record (relative names resolve in the node namespace); empty: every topic '
        'in the namespace plus /clock')),
    NodeParam('exclude', str, '', read_only=True, description=(
        'regular expression; topics it matches (re.search on the full name) are not '
        'recorded; empty: none excluded')),
    NodeParam('compression', str, 'zstd', read_only=True, description=(
        'chunk compression: zstd, lz4 or none')),
    NodeParam('chunk_size', int, 786432, min=1024, max=1 << 30, read_only=True, description=(
        'chunk size bound [bytes] (uncompressed)')),
    NodeParam('chunk_interval', float, 0.5, min=0.01, max=3600.0, read_only=True, description=(
        'chunk time bound [s]: a killed recorder loses at most the messages of this last '
        'interval')),
    NodeParam('max_bag_size', int, 0, min=0, max=1 << 62, read_only=True, description=(
        'split into the next file beyond this size [bytes]; 0: no limit')),
    NodeParam('max_bag_duration', float, 0.0, min=0.0, max=1.0e9, read_only=True, description=(
        'split into the next file after this span of log time [s]; 0: no limit')),
    NodeParam('queue_depth', int, 10000, min=1, max=1000000, read_only=True, description=(
        'subscription history depth [messages]: what may queue up between two drains')),
    NodeParam('drain_period', float, 0.05, min=0.0005, max=1.0, read_only=True, description=(
        'period of taking queued messages [s] (steady clock)')),
    NodeParam('discovery_period', float, 0.25, min=0.01, max=60.0, read_only=True,
              description='period of looking for new topics and publishers [s] (steady clock)'),
    NodeParam('clock_hold', float, 0.2, min=0.0, max=10.0, read_only=True, description=(
        'use_sim_time: how long a message may wait for the next /clock to place it in sim '
        'time [s] (wall clock)')),
    NodeParam('start_paused', bool, False, read_only=True, description=(
        'start paused (call ~/resume to record)')),
    NodeParam('grid_topics', list, list(GRID_TOPICS), read_only=True, description=(
        'topics published once per plant step with header stamps on a grid (relative names '
        'resolve in the node namespace): gaps in the stamps are counted as lost messages')),
    NodeParam('grid_period', float, 0.001, min=0.0, max=3600.0, read_only=True, description=(
        'period of the stamp grid of grid_topics [s]; 0: no grid check')),
)


@dataclasses.dataclass(frozen=True)
class RecorderOptions:
    """Every parameter of the recorder, read once (see :data:`PARAMETERS` for the meaning)."""

    output: str = ''
    overwrite: bool = False
    topics: tuple = ()
    exclude: str = ''
    compression: str = 'zstd'
    chunk_size: int = 786432
    chunk_interval: float = 0.5
    max_bag_size: int = 0
    max_bag_duration: float = 0.0
    queue_depth: int = 10000
    drain_period: float = 0.05
    discovery_period: float = 0.25
    clock_hold: float = 0.2
    start_paused: bool = False
    grid_topics: tuple = tuple(GRID_TOPICS)
    grid_period: float = 0.001

    def __post_init__(self):
        if self.compression not in COMPRESSIONS:
            raise UserError(f'compression: expected one of {", ".join(COMPRESSIONS)}, '
                            f'got {self.compression!r}')
        self.exclude_pattern   # noqa: B018 - a bad expression is refused at construction

    @functools.cached_property
    def exclude_pattern(self):
        """``exclude`` compiled (None when empty)."""
        try:
            return re.compile(self.exclude) if self.exclude else None
        except re.error as exc:
            raise UserError(f'exclude: not a valid regular expression ({exc}): '
                            f'{self.exclude!r}') from None

    @property
    def grid_period_ns(self):
        return int(round(self.grid_period * 1e9))

    @property
    def clock_hold_ns(self):
        return int(self.clock_hold * 1e9)


def default_bag_name():
    """rosbag2's default bag name: ``rosbag2_YYYY_MM_DD-HH_MM_SS`` in local time."""
    return datetime.datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')


def declare(node) -> RecorderOptions:
    """Declare the recorder's parameters on ``node``; their values as one record."""
    values = parameters.declare(node, PARAMETERS)
    values['topics'] = tuple(values['topics'])
    values['grid_topics'] = tuple(values['grid_topics'])
    return RecorderOptions(**values)
