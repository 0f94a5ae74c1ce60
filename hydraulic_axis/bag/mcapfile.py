# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""A lean MCAP writer for the recorder's hot path (chunked, indexed, with summary and CRCs).

Writes what ``mcap.writer.Writer`` (mcap 1.x) writes with chunking, every index type,
repeated schemas and channels, statistics and summary offsets, in the record layout of the MCAP
specification, at about a fifth of its cost per message: a message is one ``struct.pack`` of
its 31-byte record header plus two list appends; a chunk's records are joined, compressed and
indexed once when it is closed. Schemas and channels go into the open chunk (as mcap's writer
puts them), so a file cut short keeps them with the messages of its complete chunks.
"""

import struct
import zlib

from mcap.opcode import Opcode
import numpy as np

#: The package's one copy of the MCAP constants (the reader imports them): the magic, and the
#: record opcodes of ``mcap``'s own :class:`mcap.opcode.Opcode` as plain ints (hot path).
MAGIC = b'\x89MCAP0\r\n'
OP_HEADER, OP_FOOTER = int(Opcode.HEADER), int(Opcode.FOOTER)
OP_SCHEMA, OP_CHANNEL = int(Opcode.SCHEMA), int(Opcode.CHANNEL)
OP_MESSAGE, OP_CHUNK = int(Opcode.MESSAGE), int(Opcode.CHUNK)
OP_MESSAGE_INDEX, OP_CHUNK_INDEX = int(Opcode.MESSAGE_INDEX), int(Opcode.CHUNK_INDEX)
OP_STATISTICS, OP_METADATA = int(Opcode.STATISTICS), int(Opcode.METADATA)
OP_METADATA_INDEX, OP_SUMMARY_OFFSET = int(Opcode.METADATA_INDEX), int(Opcode.SUMMARY_OFFSET)
OP_DATA_END = int(Opcode.DATA_END)

MESSAGE_HEAD = struct.Struct('<BQHIQQ')   # opcode, length, channel, sequence, log, publish
MESSAGE_HEAD_SIZE = MESSAGE_HEAD.size      # 31 bytes
RECORD_HEAD = struct.Struct('<BQ')
_U16 = struct.Struct('<H')
U32 = struct.Struct('<I')
U64 = struct.Struct('<Q')


def _string(text):
    raw = text.encode('utf-8')
    return U32.pack(len(raw)) + raw


def _string_map(mapping):
    body = b''.join(_string(k) + _string(v) for k, v in mapping.items())
    return U32.pack(len(body)) + body


def _record(op, body):
    return RECORD_HEAD.pack(op, len(body)) + body


_ZSTD = []


def _compress(compression, data):
    if compression == 'zstd':
        if not _ZSTD:
            import zstandard
            _ZSTD.append(zstandard.ZstdCompressor())
        return _ZSTD[0].compress(data)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.compress(data)
    return data


class McapFileWriter:
    """Write one MCAP file to a binary stream.

    Parameters
    ----------
    stream : binary file
        Written sequentially; ``tell()`` must give the offset.
    compression : str
        ``'zstd'``, ``'lz4'`` or ``''`` (chunks stored uncompressed).
    """

    def __init__(self, stream, compression='zstd'):
        self._stream = stream
        self.compression = compression
        self._crc = 0
        self._schemas = []      # Schema record bodies (for the summary)
        self._channels = []     # Channel record bodies
        self._chunk_indexes = []
        self._metadata_indexes = []
        self.channel_counts = {}
        self.message_count = 0
        self.message_start = 0
        self.message_end = 0
        self._metadata_count = 0
        self._reset_chunk()

    def _reset_chunk(self):
        self._parts = []
        self._size = 0
        self._index = {}        # channel id -> ([log times], [offsets])
        self._chunk_start = None
        self._chunk_end = 0
        self._chunk_messages = 0

    @property
    def chunk_bytes(self):
        """Bytes of records in the open chunk (uncompressed)."""
        return self._size

    def _write(self, data):
        self._crc = zlib.crc32(data, self._crc)
        self._stream.write(data)

    def start(self, profile, library):
        self._write(MAGIC + _record(OP_HEADER, _string(profile) + _string(library)))

    def _add_to_chunk(self, record):
        self._parts.append(record)
        self._size += len(record)

    def register_schema(self, name, encoding, data):
        """A new schema id (1, 2, ...); its record goes into the open chunk."""
        sid = len(self._schemas) + 1
        body = _U16.pack(sid) + _string(name) + _string(encoding) + U32.pack(len(data)) + data
        self._schemas.append(body)
        self._add_to_chunk(_record(OP_SCHEMA, body))
        return sid

    def register_channel(self, topic, message_encoding, schema_id, metadata):
        """A new channel id (1, 2, ...); its record goes into the open chunk."""
        cid = len(self._channels) + 1
        body = (_U16.pack(cid) + _U16.pack(schema_id) + _string(topic)
                + _string(message_encoding) + _string_map(metadata))
        self._channels.append(body)
        self.channel_counts.setdefault(cid, 0)
        self._add_to_chunk(_record(OP_CHANNEL, body))
        return cid

    def add_message(self, channel_id, log_time, data, publish_time, sequence=0):
        """Append one message to the open chunk."""
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = ([], [])
        index[0].append(log_time)
        index[1].append(self._size)
        self._parts.append(MESSAGE_HEAD.pack(OP_MESSAGE, 22 + len(data), channel_id, sequence,
                                             log_time, publish_time))
        self._parts.append(data)
        self._size += MESSAGE_HEAD_SIZE + len(data)
        self._chunk_messages += 1
        if self._chunk_start is None or log_time < self._chunk_start:
            self._chunk_start = log_time
        if log_time > self._chunk_end:
            self._chunk_end = log_time

    def add_messages(self, channel_id, log_times, datas, publish_times):
        """Append several messages of one channel (lists of equal length)."""
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = ([], [])
        times, offsets = index
        pack = MESSAGE_HEAD.pack
        parts = self._parts
        size = self._size
        for log_time, data, publish_time in zip(log_times, datas, publish_times):
            offsets.append(size)
            parts.append(pack(OP_MESSAGE, 22 + len(data), channel_id, 0, log_time,
                              publish_time))
            parts.append(data)
            size += MESSAGE_HEAD_SIZE + len(data)
        times.extend(log_times)
        self._size = size
        self._chunk_messages += len(datas)
        lo, hi = min(log_times), max(log_times)
        if self._chunk_start is None or lo < self._chunk_start:
            self._chunk_start = lo
        if hi > self._chunk_end:
            self._chunk_end = hi

    def flush_chunk(self):
        """Close the open chunk (if it holds messages): chunk record, then its message indexes."""
        if not self._chunk_messages:
            return
        data = b''.join(self._parts)
        compressed = _compress(self.compression, data)
        start, end = self._chunk_start, self._chunk_end
        chunk = _record(OP_CHUNK, struct.pack('<QQQI', start, end, len(data), zlib.crc32(data))
                        + _string(self.compression) + U64.pack(len(compressed)) + compressed)
        offset = self._stream.tell()
        self._write(chunk)
        index_start = offset + len(chunk)
        index_offsets = {}
        records = []
        pos = index_start
        for cid in sorted(self._index):
            times, offsets = self._index[cid]
            pairs = np.empty((len(times), 2), dtype='<u8')
            pairs[:, 0] = times
            pairs[:, 1] = offsets
            record = _record(OP_MESSAGE_INDEX, _U16.pack(cid) + U32.pack(pairs.nbytes)
                             + pairs.tobytes())
            index_offsets[cid] = pos
            pos += len(record)
            records.append(record)
            self.channel_counts[cid] = self.channel_counts.get(cid, 0) + len(times)
        block = b''.join(records)
        self._write(block)
        offsets_body = b''.join(_U16.pack(c) + U64.pack(o) for c, o in index_offsets.items())
        self._chunk_indexes.append(
            struct.pack('<QQQQ', start, end, offset, len(chunk)) + U32.pack(len(offsets_body))
            + offsets_body + U64.pack(len(block)) + _string(self.compression)
            + struct.pack('<QQ', len(compressed), len(data)))
        if not self.message_count or start < self.message_start:
            self.message_start = start
        if end > self.message_end:
            self.message_end = end
        self.message_count += self._chunk_messages
        self._reset_chunk()

    def add_metadata(self, name, metadata):
        """A Metadata record (after closing the open chunk) and its index entry."""
        self.flush_chunk()
        record = _record(OP_METADATA, _string(name) + _string_map(metadata))
        offset = self._stream.tell()
        self._write(record)
        self._metadata_indexes.append(U64.pack(offset) + U64.pack(len(record)) + _string(name))
        self._metadata_count += 1

    def finish(self):
        """Close the open chunk; write data end, summary (with offsets) and footer."""
        self.flush_chunk()
        self._reset_chunk()   # schemas/channels without messages after them: in the summary
        self._write(_record(OP_DATA_END, U32.pack(self._crc)))
        summary_start = self._stream.tell()
        groups = []
        parts = []
        pos = summary_start

        def group(op, bodies):
            nonlocal pos
            if not bodies:
                return
            block = b''.join(_record(op, b) for b in bodies)
            groups.append(struct.pack('<BQQ', op, pos, len(block)))
            parts.append(block)
            pos += len(block)

        counts = b''.join(_U16.pack(c) + U64.pack(n) for c, n in self.channel_counts.items()
                          if n)
        stats = (struct.pack('<QHIIIIQQ', self.message_count, len(self._schemas),
                             len(self._channels), 0, self._metadata_count,
                             len(self._chunk_indexes), self.message_start, self.message_end)
                 + U32.pack(len(counts)) + counts)
        group(OP_SCHEMA, self._schemas)
        group(OP_CHANNEL, self._channels)
        group(OP_STATISTICS, [stats])
        group(OP_CHUNK_INDEX, self._chunk_indexes)
        group(OP_METADATA_INDEX, self._metadata_indexes)
        offset_start = pos
        summary = b''.join(parts) + b''.join(_record(OP_SUMMARY_OFFSET, g) for g in groups)
        footer_head = (RECORD_HEAD.pack(OP_FOOTER, 20)
                       + struct.pack('<QQ', summary_start, offset_start))
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._stream.write(summary + footer_head + U32.pack(crc) + MAGIC)
