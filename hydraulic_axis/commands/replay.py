# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis replay BAG``: publish a bag's messages again with their recorded timing.

The arguments of :class:`hydraulic_axis.ros.player.Player` (its docstring says what it
guarantees), in a node ``replay`` of a context of its own. Ctrl-C (or SIGTERM) stops the
replay cleanly with exit status 0 within a second, in every phase (opening the bag, waiting for
subscribers, playing, flushing): ending a replay by hand is the normal way to end it (always so
with ``--loop``), not a failure.
"""

import sys

from hydraulic_axis.interrupts import interrupting, STOP_SIGNALS
from hydraulic_axis.ros.player import (check_options, DEFAULT_CLOCK_HZ, INTERRUPTED_TEARDOWN,
                                       parse_remaps, Player)


def add_arguments(parser):
    parser.add_argument('bag', metavar='BAG', help='bag directory or .mcap file')
    parser.add_argument('--rate', type=float, default=1.0,
                        help='playback speed factor (default 1.0)')
    parser.add_argument('--loop', action='store_true', help='replay again and again')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='replay only these topics (full names as in the bag)')
    parser.add_argument('--start-offset', type=float, default=0.0, metavar='SEC',
                        help='skip the first SEC seconds of the bag')
    parser.add_argument('--clock', type=float, nargs='?', const=DEFAULT_CLOCK_HZ, default=None,
                        metavar='HZ', help='publish /clock from the bag time at HZ '
                        f'(default {DEFAULT_CLOCK_HZ:g} Hz when given without a value)')
    parser.add_argument('--remap', action='append', default=[], metavar='OLD:=NEW',
                        help='publish bag topic OLD on NEW (repeatable)')
    parser.add_argument('--wait-subscribers', type=float, default=2.0, metavar='SEC',
                        help='wait up to SEC for a subscriber on every topic before starting '
                        '(default 2; 0: start at once)')


def normalize_argv(argv):
    """Let ``--clock`` without a value stand anywhere, also right before the bag path.

    argparse gives an option with an optional value the next word whenever it does not start
    with ``-``, so ``replay --clock BAG`` would read BAG as the rate; a following word that is
    not a number is therefore left to the positional arguments.
    """
    out = list(argv)
    for i, word in enumerate(out[:-1]):
        if word == '--clock':
            try:
                float(out[i + 1])
            except ValueError:
                out[i] = f'--clock={DEFAULT_CLOCK_HZ:g}'
    return out


def run(args):
    """The command; 0 also when stopped by Ctrl-C / SIGTERM (in any phase, within 1 s)."""
    try:
        with interrupting(STOP_SIGNALS):
            return _run(args)
    except KeyboardInterrupt:
        print('replay stopped (interrupted)', flush=True)
        return 0


def _run(args):
    from hydraulic_axis.bag import open_bag

    remap = parse_remaps(args.remap)
    bag = open_bag(args.bag)
    check_options(bag, args.rate, args.start_offset, args.clock, args.topics, remap)
    if not bag.complete:   # before anything is published: where the user looks
        print(f'hydraulic-axis replay: warning: {args.bag} is UNFINISHED '
              f'({"; ".join(bag.notes)}); replaying the {bag.message_count} messages '
              f'({bag.duration * 1e-9:.3f} s) of its complete chunks', file=sys.stderr,
              flush=True)
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from hydraulic_axis.ros.util import exit_if_teardown_hangs, rclpy_init, TEARDOWN_TIMEOUT

    context = rclpy.Context()
    rclpy_init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    ended = None   # 'done' or 'interrupted'; None while an exception propagates
    try:
        node = rclpy.create_node('replay', context=context)
        player = Player(bag, node, rate=args.rate, loop=args.loop, topics=args.topics,
                        start_offset=args.start_offset, clock_hz=args.clock, remap=remap,
                        wait_subscribers=args.wait_subscribers,
                        log=lambda line: print(line, flush=True))
        player.play()
        ended = 'done'
    except KeyboardInterrupt:
        print('replay stopped (interrupted)', flush=True)
        ended = 'interrupted'
    finally:
        # the participant's teardown can hang in Fast DDS (ros/util.py explains); interrupted, it
        # gets a short while, so that the replay ends within 1 s of Ctrl-C
        if ended is not None:
            exit_if_teardown_hangs(0, timeout=INTERRUPTED_TEARDOWN if ended == 'interrupted'
                                   else TEARDOWN_TIMEOUT)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0
