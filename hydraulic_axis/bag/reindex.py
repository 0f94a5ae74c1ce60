"""Rewrite a truncated (or any) bag into a complete one: summary in every file + metadata.yaml."""

import os
from typing import NamedTuple

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.reader import open_bag
from hydraulic_axis.bag.writer import BagWriter


class ReindexResult(NamedTuple):
    """What :func:`reindex` wrote."""

    output: str
    files: list
    message_count: int
    source_complete: bool
    source_message_count: int


def default_output(path):
    """``<input without .mcap>_reindexed`` next to the input."""
    path = os.path.abspath(os.fspath(path)).rstrip(os.sep)
    if os.path.isfile(path) and path.endswith('.mcap'):
        path = path[:-len('.mcap')]
    return path + '_reindexed'


def reindex(path, out=None, overwrite=False, compression=None):
    """Copy every message of every complete chunk of ``path`` into a complete bag ``out``.

    The file structure (one output file per input file) and the topics' types, QoS and type
    hashes are kept; schemas are copied as stored. The input is only read.

    Parameters
    ----------
    path : str
        Bag directory or ``.mcap`` file (truncated or not).
    out : str, optional
        Output bag directory (default :func:`default_output`); must not hold the input.
    overwrite : bool
        Replace an existing bag at ``out``.
    compression : str, optional
        Chunk compression of the output (default: that of the input).

    Raises
    ------
    BagError
        Unreadable input, output equal to / containing the input, existing output.
    """
    bag = open_bag(path)
    out = os.path.abspath(os.fspath(out)) if out else default_output(bag.path)
    out = out.rstrip(os.sep) or os.sep
    inputs = [os.path.abspath(p) for p in bag.files]
    if out == bag.path or any(os.path.dirname(p) == out for p in inputs):
        raise BagError(f'{out}: the output would overwrite the input bag; choose another '
                       'output directory')
    if compression is None:
        compression = (bag.compression or ['zstd'])[0]
    definitions = bag.definitions
    writer = BagWriter(out, compression=compression, overwrite=overwrite)
    try:
        for topic in bag.topics.values():
            writer.add_topic(topic.name, topic.type, topic.offered_qos_yaml, topic.type_hash,
                             definition=definitions.get(topic.type))
        for index in range(len(bag.files)):
            if index:
                writer.split()
            for m in bag.messages(file_index=index):
                writer.write(m.topic, m.data, m.log_time, m.publish_time)
    finally:
        writer.close()
    return ReindexResult(out, writer.files, writer.message_count, bag.complete,
                         bag.message_count)
