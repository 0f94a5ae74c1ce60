# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Read MCAP bags: a bag directory, a single ``.mcap``, or a truncated ``.mcap`` (no footer).

Complete files are located through their summary (``mcap``'s reader); a file without a valid
footer is scanned with :class:`mcap.stream_reader.StreamReader`, keeping every complete chunk.
Chunks are then decompressed whole and their records walked with :mod:`struct`, so reading costs
about a microsecond per message and messages are never deserialised.
"""

import glob
import io
import os
import re
import struct
from typing import NamedTuple
import zlib

import numpy as np

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.losses import losses
from hydraulic_axis.bag.mcapfile import MAGIC, MESSAGE_HEAD as _MESSAGE_RECORD
from hydraulic_axis.bag.mcapfile import OP_CHANNEL, OP_CHUNK, OP_MESSAGE, OP_MESSAGE_INDEX
from hydraulic_axis.bag.mcapfile import OP_SCHEMA, RECORD_HEAD as _RECORD, U32 as _U32, U64 as _U64
from hydraulic_axis.bag.metadata import METADATA_FILE, read_metadata

_MESSAGE = struct.Struct('<HIQQ')
_CHUNK_HEAD = struct.Struct('<QQQII')


class TopicInfo(NamedTuple):
    """One topic of a bag."""

    name: str
    type: str
    count: int
    offered_qos_yaml: str
    type_hash: str


class BagMessage(NamedTuple):
    """One message as stored: CDR bytes and times [ns]."""

    topic: str
    type: str
    data: bytes
    log_time: int
    publish_time: int


class TopicData(NamedTuple):
    """All messages of one topic, in log-time order."""

    log_time: np.ndarray
    publish_time: np.ndarray
    data: list


class ChunkRef(NamedTuple):
    """Where a chunk is and what it covers."""

    file_index: int
    offset: int          # of the chunk record in the file [bytes]
    length: int          # of the chunk record [bytes]
    start_time: int      # [ns]
    end_time: int        # [ns]
    compression: str
    compressed_size: int
    uncompressed_size: int
    channels: frozenset  # channel ids with messages (empty: unknown)
    index_offsets: dict = None  # channel id -> file offset of its MessageIndex record
    index_length: int = 0       # bytes of MessageIndex records after the chunk


class BagFile:
    """One MCAP file of a bag: its channels, schemas, chunks and counts.

    Attributes
    ----------
    complete : bool
        The file has a footer and summary (False: recovered from complete chunks).
    recovered_chunks, recovered_bytes, size : int
        For a scanned file: chunks kept, bytes up to the end of the last good record, file size.
    """

    def __init__(self, path, index=0):
        self.path = path
        self.index = index
        self.size = 0
        self.complete = False
        self.profile = ''
        self.library = ''
        self.schemas = {}      # id -> (name, encoding, data bytes)
        self.channels = {}     # id -> (topic, schema_id, message_encoding, metadata dict)
        self.chunks = []
        self.channel_counts = {}
        self.message_count = 0
        self.start_time = 0
        self.end_time = 0
        self.recovered_chunks = 0
        self.recovered_bytes = 0
        self.problem = ''
        self._chunk_cache = {}
        self._scan_times = {}
        self._channel_times = None
        self._load()

    # -- loading ------------------------------------------------------------------------------
    def _load(self):
        try:
            with open(self.path, 'rb') as f:
                head = f.read(8)
                if head != MAGIC:
                    raise BagError(f'{self.path}: not an MCAP file (no MCAP magic at the start)')
                f.seek(0, io.SEEK_END)
                self.size = f.tell()
                if not self._load_summary(f):
                    self._scan(f)
        except OSError as exc:
            raise BagError(f'cannot read {self.path}: {exc.strerror or exc}') from None

    def _load_summary(self, f):
        from mcap.reader import SeekingReader
        if self.size < 8 + 9 + 20 + 8:
            return False
        f.seek(self.size - 8)
        if f.read(8) != MAGIC:
            return False
        try:
            f.seek(0)
            reader = SeekingReader(f)
            header = reader.get_header()
            summary = reader.get_summary()
        except Exception:  # noqa: BLE001 - a damaged summary: scan instead
            return False
        if summary is None or summary.statistics is None:
            return False
        self.profile, self.library = header.profile, header.library
        for sid, s in summary.schemas.items():
            self.schemas[sid] = (s.name, s.encoding, s.data)
        for cid, c in summary.channels.items():
            self.channels[cid] = (c.topic, c.schema_id, c.message_encoding, dict(c.metadata))
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            self.chunks.append(ChunkRef(
                self.index, ci.chunk_start_offset, ci.chunk_length, ci.message_start_time,
                ci.message_end_time, ci.compression, ci.compressed_size, ci.uncompressed_size,
                frozenset(ci.message_index_offsets), dict(ci.message_index_offsets),
                ci.message_index_length))
        stats = summary.statistics
        self.complete = True
        self.recovered_bytes = self.size
        if stats.message_count and not self.chunks:
            self._scan(f)   # messages outside chunks (an unchunked file): read them linearly
            return True
        self.channel_counts = dict(stats.channel_message_counts)
        self.message_count = stats.message_count
        self.start_time = stats.message_start_time
        self.end_time = stats.message_end_time
        return True

    def _scan(self, f):
        from mcap.records import Channel, Chunk, Header, Message, Schema
        from mcap.stream_reader import StreamReader
        f.seek(0)
        good_end = 8
        counts = {}
        times = []
        loose = []
        try:
            for record in StreamReader(f, emit_chunks=True, record_size_limit=None).records:
                if isinstance(record, Chunk):
                    offset = good_end
                    data = _decompress(record.compression, record.data,
                                       record.uncompressed_size)
                    if record.uncompressed_crc and zlib.crc32(data) != record.uncompressed_crc:
                        raise ValueError('chunk CRC mismatch')
                    chunk_counts = {}
                    t_min, t_max = self._walk_counts(data, chunk_counts)
                    end = f.tell()
                    self.chunks.append(ChunkRef(
                        self.index, offset, end - offset, t_min, t_max, record.compression,
                        len(record.data), record.uncompressed_size, frozenset(chunk_counts)))
                    for cid, n in chunk_counts.items():
                        counts[cid] = counts.get(cid, 0) + n
                    if chunk_counts:
                        times.extend((t_min, t_max))
                    self.recovered_chunks += 1
                elif isinstance(record, Header):
                    self.profile, self.library = record.profile, record.library
                elif isinstance(record, Schema):
                    self.schemas[record.id] = (record.name, record.encoding, record.data)
                elif isinstance(record, Channel):
                    self.channels[record.id] = (record.topic, record.schema_id,
                                                record.message_encoding, dict(record.metadata))
                elif isinstance(record, Message):
                    # an unchunked file: gather its messages into in-memory pseudo-chunks
                    loose.append(_MESSAGE_RECORD.pack(
                        OP_MESSAGE, 22 + len(record.data), record.channel_id, record.sequence,
                        record.log_time, record.publish_time) + record.data)
                    if len(loose) >= 4096:
                        self._loose_chunk(loose, counts, times)
                good_end = f.tell()
        except Exception as exc:  # noqa: BLE001 - the end of the usable data
            self.problem = f'{type(exc).__name__}: {exc}'.strip()
        self._loose_chunk(loose, counts, times)
        self.recovered_bytes = min(good_end, self.size)
        self._channel_times = {cid: tuple(span) for cid, span in self._scan_times.items()}
        self.channel_counts = counts
        self.message_count = sum(counts.values())
        if times:
            self.start_time, self.end_time = min(times), max(times)

    def _loose_chunk(self, loose, counts, times):
        if not loose:
            return
        data = b''.join(loose)
        loose.clear()
        chunk_counts = {}
        t_min, t_max = self._walk_counts(data, chunk_counts)
        key = -1 - len(self._chunk_cache)
        self._chunk_cache[key] = data
        self.chunks.append(ChunkRef(self.index, key, 0, t_min, t_max, '', len(data), len(data),
                                    frozenset(chunk_counts)))
        for cid, n in chunk_counts.items():
            counts[cid] = counts.get(cid, 0) + n
        times.extend((t_min, t_max))

    def _walk_counts(self, buf, counts):
        """Count messages per channel in a decompressed chunk; collect schemas and channels."""
        t_min, t_max = None, 0
        times = self._scan_times
        pos, n = 0, len(buf)
        unpack_record = _RECORD.unpack_from
        unpack_message = _MESSAGE.unpack_from
        while pos + 9 <= n:
            op, length = unpack_record(buf, pos)
            start = pos + 9
            pos = start + length
            if pos > n:
                raise ValueError('record runs past the end of its chunk')
            if op == OP_MESSAGE:
                cid, _, log_time, _ = unpack_message(buf, start)
                counts[cid] = counts.get(cid, 0) + 1
                span = times.get(cid)
                if span is None:
                    times[cid] = [log_time, log_time]
                elif log_time < span[0]:
                    span[0] = log_time
                elif log_time > span[1]:
                    span[1] = log_time
                if t_min is None or log_time < t_min:
                    t_min = log_time
                if log_time > t_max:
                    t_max = log_time
            elif op in (OP_SCHEMA, OP_CHANNEL):
                self._inner_record(op, buf[start:pos])
        return (t_min or 0), t_max

    def _inner_record(self, op, body):
        from mcap.data_stream import ReadDataStream
        from mcap.records import Channel, Schema
        stream = ReadDataStream(io.BytesIO(body))
        if op == OP_SCHEMA:
            s = Schema.read(stream)
            self.schemas.setdefault(s.id, (s.name, s.encoding, s.data))
        else:
            c = Channel.read(stream)
            self.channels.setdefault(c.id, (c.topic, c.schema_id, c.message_encoding,
                                            dict(c.metadata)))

    def channel_times(self):
        """Channel id -> (first, last) log time [ns], from the message indexes."""
        if self._channel_times is not None:
            return self._channel_times
        spans = {}
        with open(self.path, 'rb') as f:
            for ref in self.chunks:
                if not ref.index_length:
                    continue
                f.seek(ref.offset + ref.length)
                block = f.read(ref.index_length)
                pos = 0
                while pos + 15 <= len(block):
                    op, length = _RECORD.unpack_from(block, pos)
                    if op == OP_MESSAGE_INDEX:
                        (cid,) = struct.unpack_from('<H', block, pos + 9)
                        (nbytes,) = _U32.unpack_from(block, pos + 11)
                        pairs = np.frombuffer(block, dtype='<u8', count=nbytes // 8,
                                              offset=pos + 15)
                        if pairs.size:
                            t = pairs[0::2]
                            lo, hi = int(t.min()), int(t.max())
                            old = spans.get(cid)
                            spans[cid] = (lo, hi) if old is None else (min(old[0], lo),
                                                                       max(old[1], hi))
                    pos += 9 + length
        self._channel_times = spans
        return spans

    # -- chunk data ---------------------------------------------------------------------------
    def chunk_data(self, ref, f=None):
        """Decompressed records of one chunk (bytes)."""
        cached = self._chunk_cache.get(ref.offset)
        if cached is not None:
            return cached
        own = f is None
        if own:
            f = open(self.path, 'rb')
        try:
            f.seek(ref.offset)
            raw = f.read(ref.length)
        finally:
            if own:
                f.close()
        op, _ = _RECORD.unpack_from(raw, 0)
        if op != OP_CHUNK:
            raise BagError(f'{self.path}: no chunk at offset {ref.offset}')
        _, _, size, crc, clen = _CHUNK_HEAD.unpack_from(raw, 9)
        pos = 9 + _CHUNK_HEAD.size
        compression = raw[pos:pos + clen].decode()
        pos += clen
        (dlen,) = _U64.unpack_from(raw, pos)
        pos += 8
        try:
            return _decompress(compression, raw[pos:pos + dlen], size)
        except Exception as exc:  # noqa: BLE001
            raise BagError(f'{self.path}: chunk at offset {ref.offset} cannot be read '
                           f'({exc})') from None

    def topic_of(self, cid):
        return self.channels[cid][0]


def _decompress(compression, data, size):
    if compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(data)
    if compression == '':
        if len(data) != size:
            raise ValueError('uncompressed chunk is short')
        return bytes(data)
    raise BagError(f'unsupported chunk compression {compression!r}')


def _walk_messages(buf, wanted, cids, logs, pubs, datas):
    """Append the messages of a decompressed chunk (channels in ``wanted``, or all if None)."""
    pos, n = 0, len(buf)
    unpack_record = _RECORD.unpack_from
    unpack_message = _MESSAGE.unpack_from
    mv = memoryview(buf)
    append_c, append_l, append_p, append_d = cids.append, logs.append, pubs.append, datas.append
    while pos + 9 <= n:
        op, length = unpack_record(buf, pos)
        start = pos + 9
        pos = start + length
        if op == OP_MESSAGE:
            cid, _, log_time, pub_time = unpack_message(buf, start)
            if wanted is None or cid in wanted:
                append_c(cid)
                append_l(log_time)
                append_p(pub_time)
                append_d(bytes(mv[start + 22:pos]))


def _gather_u64(arr, positions):
    """Little-endian uint64 values at arbitrary byte positions of a uint8 array."""
    idx = positions[:, None] + np.arange(8)
    return np.ascontiguousarray(arr[idx]).view('<u8').ravel()


def _indexed_messages(data, ref, cid, f):
    """(log times, publish times, payloads) of channel ``cid`` in one indexed chunk."""
    f.seek(ref.index_offsets[cid])
    head = f.read(15)
    (nbytes,) = _U32.unpack_from(head, 11)
    pairs = np.frombuffer(f.read(nbytes), dtype='<u8')
    pos = np.sort(pairs[1::2]).astype(np.int64)
    arr = np.frombuffer(data, dtype=np.uint8)
    lengths = _gather_u64(arr, pos + 1).astype(np.int64)
    log = _gather_u64(arr, pos + 9 + 6).astype(np.int64)
    pub = _gather_u64(arr, pos + 9 + 14).astype(np.int64)
    starts = (pos + 9 + 22).tolist()
    ends = (pos + 9 + lengths).tolist()
    return log, pub, [data[a:b] for a, b in zip(starts, ends)]


def _file_sort_key(path):
    match = re.search(r'_(\d+)\.mcap$', os.path.basename(path))
    return (int(match.group(1)) if match else -1, os.path.basename(path))


class Bag:
    """A bag opened for reading (see :func:`open_bag`).

    Attributes
    ----------
    path : str
        What was opened (directory or file).
    files : list of str
        The MCAP files, in order.
    complete : bool
        False if a file lacks its summary (truncated) or a directory lacks metadata.yaml.
    notes : list of str
        What was unusual (metadata missing, files recovered, ...).
    """

    def __init__(self, path):
        self.path = os.path.abspath(os.fspath(path))
        self.directory = None
        self.metadata = None
        self.notes = []
        self._bag_files = []
        self._open()
        self._build_topics()

    def _open(self):
        path = self.path
        if not os.path.exists(path):
            raise BagError(f'{path}: no such file or directory')
        if os.path.isfile(path) and os.path.basename(path) == METADATA_FILE:
            path = self.path = os.path.dirname(path)
        if os.path.isdir(path):
            self.directory = path
            self.metadata = read_metadata(path)
            if self.metadata is not None:
                rel = self.metadata.get('relative_file_paths') or []
                paths = [os.path.join(path, r) for r in rel]
                missing = [p for p in paths if not os.path.isfile(p)]
                if missing:
                    raise BagError(f'{path}: metadata.yaml lists {len(missing)} missing file(s), '
                                   f'e.g. {os.path.basename(missing[0])}')
                if not paths:
                    raise BagError(f'{path}: metadata.yaml lists no files')
            else:
                paths = sorted(glob.glob(os.path.join(glob.escape(path), '*.mcap')),
                               key=_file_sort_key)
                if not paths:
                    raise BagError(f'{path}: not a bag (no metadata.yaml and no .mcap files)')
                self.notes.append('metadata.yaml is missing: read the .mcap files found in the '
                                  'directory (unfinished recording?)')
        else:
            paths = [path]
        for i, p in enumerate(paths):
            self._bag_files.append(BagFile(p, i))
        for bf in self._bag_files:
            if not bf.complete:
                self.notes.append(
                    f'{os.path.basename(bf.path)} is unfinished (no summary): recovered '
                    f'{bf.message_count} messages in {bf.recovered_chunks} complete chunks '
                    f'({bf.recovered_bytes} of {bf.size} bytes)')

    def _build_topics(self):
        meta_topics = {}
        if self.metadata is not None:
            for entry in self.metadata.get('topics_with_message_count') or []:
                m = entry['topic_metadata']
                meta_topics[m['name']] = m
        self._keys = {}
        topics = {}
        for bf in self._bag_files:
            for cid, (topic, sid, encoding, metadata) in bf.channels.items():
                schema = bf.schemas.get(sid)
                type_name = schema[0] if schema else meta_topics.get(topic, {}).get('type', '')
                self._keys[(bf.index, cid)] = (topic, type_name)
                known = topics.get(topic)
                qos = metadata.get('offered_qos_profiles',
                                   meta_topics.get(topic, {}).get('offered_qos_profiles', ''))
                type_hash = metadata.get('topic_type_hash',
                                         meta_topics.get(topic, {}).get('type_description_hash',
                                                                        ''))
                count = bf.channel_counts.get(cid, 0)
                if known is None:
                    topics[topic] = TopicInfo(topic, type_name, count, qos or '', type_hash or '')
                else:
                    topics[topic] = known._replace(count=known.count + count)
        for name, m in meta_topics.items():
            if name not in topics:
                topics[name] = TopicInfo(name, m.get('type', ''), 0,
                                         m.get('offered_qos_profiles') or '',
                                         m.get('type_description_hash') or '')
        self.topics = topics

    # -- summary properties -------------------------------------------------------------------
    @property
    def custom_data(self):
        """``custom_data`` of metadata.yaml (str -> str); without metadata.yaml that of the
        ``rosbag2`` metadata record of the last complete file; {} if neither has any."""
        if self.metadata is not None:
            return _string_map(self.metadata.get('custom_data'))
        for bf in reversed(self._bag_files):
            if bf.complete:
                return _string_map(_file_custom_data(bf.path))
        return {}

    def losses(self):
        """The loss account (:func:`hydraulic_axis.bag.losses.losses`)."""
        return losses(self)

    @property
    def definitions(self):
        """Type name -> schema text (``ros2msg``) as stored in the files."""
        out = {}
        for bf in self._bag_files:
            for name, encoding, data in bf.schemas.values():
                if encoding == 'ros2msg':
                    out.setdefault(name, bytes(data).decode('utf-8', 'replace'))
        return out

    def topic_times(self):
        """Topic -> (first, last) log time [ns] of its messages."""
        out = {}
        for bf in self._bag_files:
            for cid, (lo, hi) in bf.channel_times().items():
                key = self._keys.get((bf.index, cid))
                if key is None:
                    continue
                old = out.get(key[0])
                out[key[0]] = (lo, hi) if old is None else (min(old[0], lo), max(old[1], hi))
        return out

    @property
    def files(self):
        return [bf.path for bf in self._bag_files]

    @property
    def bag_files(self):
        """Per-file details (:class:`BagFile`)."""
        return list(self._bag_files)

    @property
    def complete(self):
        return all(bf.complete for bf in self._bag_files) and (
            self.directory is None or self.metadata is not None)

    @property
    def message_count(self):
        return sum(bf.message_count for bf in self._bag_files)

    @property
    def start_time(self):
        times = [bf.start_time for bf in self._bag_files if bf.message_count]
        return min(times) if times else 0

    @property
    def end_time(self):
        times = [bf.end_time for bf in self._bag_files if bf.message_count]
        return max(times) if times else 0

    @property
    def duration(self):
        """end_time - start_time [ns]."""
        return self.end_time - self.start_time

    @property
    def size(self):
        """Total size of the MCAP files [bytes]."""
        return sum(bf.size for bf in self._bag_files)

    @property
    def compression(self):
        """Chunk compressions used, e.g. ``['zstd']`` (``'none'`` for uncompressed chunks)."""
        found = []
        for bf in self._bag_files:
            for ref in bf.chunks:
                name = ref.compression or 'none'
                if name not in found:
                    found.append(name)
        return found

    @property
    def chunk_count(self):
        return sum(len(bf.chunks) for bf in self._bag_files)

    # -- messages -----------------------------------------------------------------------------
    def _wanted(self, topics):
        """Per file: set of channel ids to read (None: all)."""
        if topics is None:
            known = {bf.index: set() for bf in self._bag_files}
            for index, cid in self._keys:
                known[index].add(cid)
            return known   # messages on a channel without a Channel record are skipped
        if isinstance(topics, str):
            topics = [topics]
        names = set(topics)
        unknown = names - set(self.topics)
        if unknown:
            raise BagError(f'{self.path}: no topic {", ".join(sorted(unknown))} in the bag '
                           f'(topics: {", ".join(sorted(self.topics)) or "none"})')
        wanted = {bf.index: set() for bf in self._bag_files}
        for (index, cid), (topic, _) in self._keys.items():
            if topic in names:
                wanted[index].add(cid)
        return wanted

    def _groups(self, wanted, file_index=None):
        """Chunks to read, sorted by start time, grouped where their time ranges overlap."""
        refs = []
        for bf in self._bag_files:
            if file_index is not None and bf.index != file_index:
                continue
            w = wanted[bf.index]
            for ref in bf.chunks:
                if w is not None and ref.channels and not (ref.channels & w):
                    continue
                if w is not None and not w:
                    continue
                refs.append(ref)
        refs.sort(key=lambda r: (r.start_time, r.file_index, r.offset))
        group, group_end = [], None
        for ref in refs:
            if group and ref.start_time >= group_end:
                yield group
                group, group_end = [], None
            group.append(ref)
            group_end = ref.end_time if group_end is None else max(group_end, ref.end_time)
        if group:
            yield group

    def _read_groups(self, topics, file_index=None):
        """Yield lists (file indices, channel ids, log times, publish times, payloads).

        One yield per group of time-overlapping chunks, sorted by log time.
        """
        wanted = self._wanted(topics)
        handles = {}
        try:
            for group in self._groups(wanted, file_index):
                files, cids, logs, pubs, datas = [], [], [], [], []
                for ref in group:
                    bf = self._bag_files[ref.file_index]
                    f = handles.get(ref.file_index)
                    if f is None and ref.offset not in bf._chunk_cache:
                        f = handles[ref.file_index] = open(bf.path, 'rb')
                    before = len(cids)
                    _walk_messages(bf.chunk_data(ref, f), wanted[ref.file_index], cids, logs,
                                   pubs, datas)
                    files.extend([ref.file_index] * (len(cids) - before))
                if len(logs) > 1:
                    log_arr = np.fromiter(logs, dtype=np.uint64, count=len(logs))
                    if np.any(log_arr[1:] < log_arr[:-1]):
                        order = np.argsort(log_arr, kind='stable').tolist()
                        files = [files[i] for i in order]
                        cids = [cids[i] for i in order]
                        logs = [logs[i] for i in order]
                        pubs = [pubs[i] for i in order]
                        datas = [datas[i] for i in order]
                yield files, cids, logs, pubs, datas
        except OSError as exc:
            raise BagError(f'cannot read {self.path}: {exc.strerror or exc}') from None
        finally:
            for f in handles.values():
                f.close()

    def messages(self, topics=None, file_index=None):
        """Messages in log-time order (ties: file order), never deserialised.

        Parameters
        ----------
        topics : iterable of str or str, optional
            Only these topics (default: all).
        file_index : int, optional
            Only the messages of this file (index into :attr:`files`).

        Yields
        ------
        BagMessage
        """
        keys = self._keys
        new = BagMessage._make
        for files, cids, logs, pubs, datas in self._read_groups(topics, file_index):
            names = [keys[key] for key in zip(files, cids)]
            for (topic, type_name), data, log_time, pub_time in zip(names, datas, logs, pubs):
                yield new((topic, type_name, data, log_time, pub_time))

    def read_topic(self, topic):
        """All messages of one topic at once (the fast path); see :meth:`read_topics`.

        Returns
        -------
        TopicData
            ``log_time`` and ``publish_time`` as int64 arrays [ns], ``data`` a list of the CDR
            payloads (bytes), in log-time order (ties: file order).
        """
        return self.read_topics([topic])[topic]

    def read_topics(self, topics):
        """Several topics in one pass over the chunks (each chunk decompressed once).

        Chunks with a message index are read through it (vectorised with numpy); others are
        walked record by record.

        Returns
        -------
        dict
            topic -> :class:`TopicData` (log-time order, ties in file order).
        """
        if isinstance(topics, str):
            topics = [topics]
        topics = list(dict.fromkeys(topics))
        wanted = self._wanted(topics)
        parts = {t: ([], [], []) for t in topics}
        try:
            for bf in self._bag_files:
                cids = wanted[bf.index]
                if not cids:
                    continue
                with open(bf.path, 'rb') as f:
                    for ref in bf.chunks:
                        relevant = (cids & ref.channels) if ref.channels else cids
                        if not relevant:
                            continue
                        data = bf.chunk_data(ref, f)
                        if ref.index_offsets and all(c in ref.index_offsets for c in relevant):
                            for cid in sorted(relevant):
                                log, pub, datas = _indexed_messages(data, ref, cid, f)
                                self._add_part(parts, bf.index, cid, log, pub, datas)
                            continue
                        c_c, c_l, c_p, c_d = [], [], [], []
                        _walk_messages(data, relevant, c_c, c_l, c_p, c_d)
                        chan = np.array(c_c, dtype=np.int64)
                        log = np.array(c_l, dtype=np.int64)
                        pub = np.array(c_p, dtype=np.int64)
                        for cid in sorted(relevant):
                            if len(relevant) == 1:
                                self._add_part(parts, bf.index, cid, log, pub, c_d)
                                continue
                            sel = np.flatnonzero(chan == cid)
                            self._add_part(parts, bf.index, cid, log[sel], pub[sel],
                                           [c_d[i] for i in sel.tolist()])
        except OSError as exc:
            raise BagError(f'cannot read {self.path}: {exc.strerror or exc}') from None
        out = {}
        for topic, (logs, pubs, datas) in parts.items():
            log = np.concatenate(logs) if logs else np.zeros(0, dtype=np.int64)
            pub = np.concatenate(pubs) if pubs else np.zeros(0, dtype=np.int64)
            if log.size > 1 and np.any(log[1:] < log[:-1]):
                order = np.argsort(log, kind='stable')
                log, pub = log[order], pub[order]
                datas = [datas[i] for i in order.tolist()]
            out[topic] = TopicData(log, pub, datas)
        return out

    def _add_part(self, parts, file_index, cid, log, pub, datas):
        logs, pubs, all_datas = parts[self._keys[(file_index, cid)][0]]
        logs.append(log)
        pubs.append(pub)
        all_datas.extend(datas)

    def raw(self, topic):
        """The CDR payloads (list of bytes) of one topic in log-time order."""
        return self.read_topic(topic).data

    def __repr__(self):
        return (f'Bag({self.path!r}, {self.message_count} messages, {len(self.topics)} topics, '
                f'complete={self.complete})')


def _string_map(value):
    if not isinstance(value, dict):
        return {}
    return {str(k): '' if v is None else str(v) for k, v in value.items()}


def _file_custom_data(path):
    """custom_data of the ``rosbag2`` metadata record of a complete MCAP file (or None)."""
    from mcap.reader import SeekingReader

    from hydraulic_axis import yamlutil
    try:
        with open(path, 'rb') as f:
            for record in SeekingReader(f).iter_metadata():
                if record.name == 'rosbag2':
                    info = yamlutil.safe_load(record.metadata.get('serialized_metadata', ''))
                    return info['rosbag2_bagfile_information'].get('custom_data')
    except Exception:  # noqa: BLE001 - no usable record: no custom data
        return None
    return None


def open_bag(path):
    """Open a bag directory, a single ``.mcap`` file or a truncated ``.mcap`` file.

    Raises
    ------
    BagError
        The path is missing, not MCAP, or not a bag (one line naming the path).
    """
    return Bag(path)
