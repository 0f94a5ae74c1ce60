# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis reindex BAG [--out DIR]``: make a complete bag from a truncated one."""

from hydraulic_axis.bag.reindex import reindex


def add_arguments(parser):
    parser.add_argument('bag', metavar='BAG',
                        help='bag directory or .mcap file (truncated or not)')
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='output bag directory (default: BAG_reindexed next to the input; '
                             'the input is not modified unless --in-place)')
    parser.add_argument('--overwrite', action='store_true',
                        help='replace an existing bag at --out')
    parser.add_argument('--in-place', action='store_true',
                        help='replace the input by the complete copy (written to a temporary '
                             'directory first)')
    parser.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default=None,
                        help='chunk compression of the output (default: as the input)')


def run(args):
    result = reindex(args.bag, args.out, overwrite=args.overwrite, compression=args.compression,
                     in_place=args.in_place)
    state = 'complete' if result.source_complete else 'unfinished'
    print(f'read {result.source_message_count} messages from the {state} bag {args.bag}')
    print(f'wrote {result.message_count} messages to {result.output} '
          f'({len(result.files)} file(s) + metadata.yaml)')
    return 0
