# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Rewrite a truncated (or any) bag into a complete one: summary in every file + metadata.yaml."""

import os
from typing import NamedTuple

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.metadata import METADATA_FILE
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


def reindex(path, out=None, overwrite=False, compression=None, in_place=False):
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
    in_place : bool
        Replace the input instead: a bag directory gets complete ``<dir>_<i>.mcap`` files and a
        ``metadata.yaml`` (its old ``.mcap`` files are removed once the new ones are in place);
        a single file is replaced by its complete version. Written to a temporary directory
        first, so the input is only touched once the copy is complete.

    Raises
    ------
    BagError
        Unreadable input, output equal to / containing the input, existing output.
    """
    bag = open_bag(path)
    if in_place:
        if out:
            raise BagError('give either an output directory or in-place, not both')
        return _reindex_in_place(bag, compression)
    out = os.path.abspath(os.fspath(out)) if out else default_output(bag.path)
    out = out.rstrip(os.sep) or os.sep
    inputs = [os.path.abspath(p) for p in bag.files]
    if out == bag.path or any(os.path.dirname(p) == out for p in inputs):
        raise BagError(f'{out}: the output would overwrite the input bag; choose another '
                       'output directory')
    writer = _copy(bag, out, compression, overwrite)
    return ReindexResult(out, writer.files, writer.message_count, bag.complete,
                         bag.message_count)


def _copy(bag, out, compression, overwrite, file_stem=None):
    if compression is None:
        compression = (bag.compression or ['zstd'])[0]
    definitions = bag.definitions
    writer = BagWriter(out, compression=compression, overwrite=overwrite, file_stem=file_stem)
    try:
        for topic in bag.topics.values():
            writer.add_topic(topic.name, topic.type, topic.offered_qos_yaml, topic.type_hash,
                             definition=definitions.get(topic.type))
        for index in range(len(bag.files)):
            if index:
                writer.split()
            for m in bag.messages(file_index=index):
                writer.write(m.topic, m.data, m.log_time, m.publish_time)
        for key, value in bag.custom_data.items():   # e.g. the recorder's loss account
            writer.set_custom_data(key, value)
    finally:
        writer.close()
    return writer


def _reindex_in_place(bag, compression):
    target = bag.directory or bag.path
    tmp = target.rstrip(os.sep) + '.reindexing'
    if os.path.lexists(tmp):
        raise BagError(f'{tmp} exists (an interrupted in-place reindex?): remove it first')
    if bag.directory is not None:
        writer = _copy(bag, tmp, compression, False, os.path.basename(bag.directory))
    else:
        if len(bag.files) != 1:
            raise BagError(f'{target}: in-place needs a bag directory or one .mcap file')
        writer = _copy(bag, tmp, compression, False, 'part')
    try:
        if bag.directory is not None:
            new_names = [os.path.basename(p) for p in writer.files]
            for p in writer.files:
                os.replace(p, os.path.join(target, os.path.basename(p)))
            os.replace(os.path.join(tmp, METADATA_FILE), os.path.join(target, METADATA_FILE))
            for old in bag.files:
                if os.path.basename(old) not in new_names and os.path.dirname(
                        os.path.abspath(old)) == target:
                    os.remove(old)
            files = [os.path.join(target, n) for n in new_names]
        else:
            os.replace(writer.files[0], target)
            os.remove(os.path.join(tmp, METADATA_FILE))
            files = [target]
        os.rmdir(tmp)
    except OSError as exc:
        raise BagError(f'cannot replace {target} by its reindexed copy in {tmp}: '
                       f'{exc.strerror or exc}') from None
    return ReindexResult(target, files, writer.message_count, bag.complete, bag.message_count)
