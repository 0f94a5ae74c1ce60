# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis info BAG``: summarise a bag like ``ros2 bag info``."""

import datetime
import json
import os

from hydraulic_axis.bag.reader import open_bag
from hydraulic_axis.ros.interface import STEP_STATISTICS_KEY


def add_arguments(parser):
    parser.add_argument('bag', metavar='BAG',
                        help='bag directory, .mcap file, or unfinished .mcap of a killed recorder')


def human_size(n):
    """``'1.2 MiB'`` of a size [bytes]."""
    size = float(n)
    for unit in ('B', 'KiB', 'MiB', 'GiB', 'TiB'):
        if size < 1024.0 or unit == 'TiB':
            return f'{size:.0f} {unit}' if unit == 'B' else f'{size:.1f} {unit}'
        size /= 1024.0
    return f'{n} B'


def human_time(ns):
    """UTC date and time with ns, plus the raw ns."""
    seconds, rest = divmod(int(ns), 1_000_000_000)
    stamp = datetime.datetime.fromtimestamp(seconds, tz=datetime.timezone.utc)
    return f'{stamp:%b %d %Y %H:%M:%S}.{rest:09d} UTC ({int(ns)} ns)'


def step_loop_lines(bag):
    """One line per plant whose step-loop account the bag holds (custom_data, doc/ros.md
    "Real time and overload")."""
    text = (bag.custom_data or {}).get(STEP_STATISTICS_KEY)
    if not text:
        return []
    try:
        accounts = json.loads(text)
    except ValueError:
        return [f'{STEP_STATISTICS_KEY} is not JSON']
    out = []
    for topic, a in sorted(accounts.items()):
        try:
            line = (f"{topic}: {a.get('level', '?')}, {a['steps']} steps, "
                    f"{a.get('clock_mode', 'realtime')}")
            if a.get('clock_mode') != 'simulated':
                line += (f", lateness p99 {a['lateness_p99_us']:.0f} us, max "
                         f"{a['lateness_max_us'] * 1e-3:.1f} ms, {a['late_steps']} late steps "
                         f"(> {a['late_step_bound_ms']:g} ms), {a['slipped_s']:g} s skipped")
        except (KeyError, TypeError, ValueError, AttributeError):
            line = f'{topic}: an account without the expected figures'
        out.append(line)
    return out


def format_info(bag):
    """The ``info`` text of an open bag (list of lines)."""
    width = 19
    lines = []

    def row(label, value):
        lines.append(f'{label + ":":<{width}}{value}')

    files = bag.bag_files
    name_w = max(len(os.path.basename(bf.path)) for bf in files)
    for i, bf in enumerate(files):
        state = '' if bf.complete else ', unfinished'
        text = (f'{os.path.basename(bf.path):<{name_w}}  ({bf.message_count} messages, '
                f'{human_size(bf.size)}{state})')
        if i == 0:
            row('Files', text)
        else:
            lines.append(' ' * width + text)
    row('Bag size', f'{human_size(bag.size)} ({bag.size} bytes)')
    row('Storage id', 'mcap')
    if bag.metadata is not None:
        row('ROS Distro', bag.metadata.get('ros_distro', ''))
    row('Status', 'complete' if bag.complete else 'UNFINISHED')
    for note in bag.notes:
        lines.append(' ' * width + note)
    if not bag.complete:
        lines.append(' ' * width + f'repair with: hydraulic-axis reindex {bag.path}')
    account = bag.losses()
    found = account.describe(origin=bag.start_time)
    if account.source == 'stamps':
        found[0] += '; no account of the recorder in the bag: checked the stamps now'
    elif account.source == 'none':
        found = ['not recorded in the bag, no stamped per-step topic to check']
    row('Losses', found[0])
    for text in found[1:]:
        lines.append(' ' * width + text)
    for i, text in enumerate(step_loop_lines(bag)):
        if i == 0:
            row('Step loop', text)
        else:
            lines.append(' ' * width + text)
    duration = bag.duration
    row('Duration', f'{duration / 1e9:.9f}s')
    if bag.message_count:
        row('Start', human_time(bag.start_time))
        row('End', human_time(bag.end_time))
    row('Messages', str(bag.message_count))
    row('Chunks', f'{bag.chunk_count}')
    row('Compression', f'{", ".join(bag.compression) or "none"} (per chunk)')
    topics = sorted(bag.topics.values(), key=lambda t: t.name)
    if not topics:
        row('Topic information', '')
    name_w = max((len(t.name) for t in topics), default=0)
    type_w = max((len(t.type) for t in topics), default=0)
    count_w = max((len(str(t.count)) for t in topics), default=0)
    spans = bag.topic_times()
    for i, t in enumerate(topics):
        first, last = spans.get(t.name, (0, 0))
        rate = (t.count - 1) / ((last - first) / 1e9) if t.count > 1 and last > first else 0.0
        text = (f'Topic: {t.name:<{name_w}} | Type: {t.type:<{type_w}} | '
                f'Count: {t.count:>{count_w}} | Rate: {rate:9.2f} Hz | '
                'Serialization Format: cdr')
        if i == 0:
            row('Topic information', text)
        else:
            lines.append(' ' * width + text)
    return lines


def run(args):
    """Exit status 0 for every readable bag: an unfinished one is summarised too (Status:
    UNFINISHED), with one warning line on stderr; 2 when it cannot be read at all."""
    import sys
    bag = open_bag(args.bag)
    print('\n'.join(format_info(bag)))
    sys.stdout.flush()
    if not bag.complete:
        print(f'hydraulic-axis info: warning: {args.bag} is UNFINISHED ({"; ".join(bag.notes)}); '
              f'summarised what its complete chunks hold; repair with: hydraulic-axis reindex '
              f'{args.bag}', file=sys.stderr)
    return 0
