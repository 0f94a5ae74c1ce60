# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Write rosbag2-compatible MCAP bags (a directory of ``<name>_<i>.mcap`` + ``metadata.yaml``)."""

import os
import re
import shutil
import threading
import time

from hydraulic_axis.bag.errors import BagError
from hydraulic_axis.bag.mcapfile import McapFileWriter
from hydraulic_axis.bag.metadata import build_metadata, dump_metadata, write_metadata
from hydraulic_axis.bag.msgdef import message_definition, split_type_name
from hydraulic_axis.bag.qosyaml import load_profiles

COMPRESSIONS = {'zstd': 'zstd', 'lz4': 'lz4', 'none': '', '': ''}
DEFAULT_CHUNK_SIZE = 786432  # rosbag2's MCAP default [bytes]
DEFAULT_CHUNK_INTERVAL = 0.5  # [s]


def _library():
    try:
        from importlib.metadata import version
        mcap_version = version('mcap')
    except Exception:  # noqa: BLE001 - only a label
        mcap_version = '?'
    from hydraulic_axis import __version__
    return f'hydraulic_axis {__version__}; mcap-python {mcap_version}'


def _oserror(path, exc):
    err = BagError(f'cannot write {path}: {exc.strerror or exc}')
    err.errno = exc.errno
    return err


BAG_FILES = re.compile(r'.*\.mcap$|metadata\.yaml$')


def _is_bag_entry(name):
    return BAG_FILES.match(name) is not None


def _fsync_dir(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def prepare_directory(directory, overwrite=False):
    """Check the bag directory and create it if absent; where to write, and what it replaces.

    An existing bag is never touched here: with ``overwrite`` the new bag is written into a
    staging directory next to it (``.<name>.new-<pid>-<n>``) and swapped in by
    :func:`replace_directory` once complete.

    Returns
    -------
    (str, bool)
        The directory to write the files into, and whether it is a staging directory.

    Raises
    ------
    BagError
        If ``directory`` is a file, a non-empty directory (without ``overwrite``), a directory
        holding anything but a bag (with ``overwrite``), or cannot be created or written.
    """
    if os.path.lexists(directory) and not os.path.isdir(directory):
        raise BagError(f'{directory} exists and is not a directory: refusing to overwrite it')
    if os.path.isdir(directory):
        entries = os.listdir(directory)
        if entries and not overwrite:
            kind = ('a bag' if any(_is_bag_entry(e) for e in entries)
                    else 'a non-empty directory')
            raise BagError(f'{directory} already exists ({kind}): refusing to overwrite it '
                           '(choose another output or ask to overwrite)')
        if entries:
            if not any(_is_bag_entry(e) for e in entries):
                raise BagError(f'{directory} is a non-empty directory but not a bag (no '
                               'metadata.yaml, no .mcap): refusing to overwrite it')
            parent, name = os.path.split(directory)
            for n in range(1000):
                staging = os.path.join(parent, f'.{name}.new-{os.getpid()}-{n}')
                try:
                    os.mkdir(staging)
                    break
                except FileExistsError:
                    continue
                except OSError as exc:
                    raise BagError(f'cannot create staging directory {staging} to overwrite '
                                   f'{directory}: {exc.strerror or exc}') from None
            else:
                raise BagError(f'cannot create a staging directory next to {directory}')
            return staging, True
    else:
        try:
            os.makedirs(directory)
        except OSError as exc:
            raise BagError(f'cannot create bag directory {directory}: '
                           f'{exc.strerror or exc}') from None
    if not os.access(directory, os.W_OK | os.X_OK):
        raise BagError(f'cannot write into bag directory {directory}: permission denied')
    return directory, False


def replace_directory(staging, directory):
    """Put the complete bag in ``staging`` in place of the bag in ``directory``.

    Entries of the old directory that are not bag files (notes, plots) move into the new one
    first. Then: rename the old directory aside (``.<name>.old-<pid>``), rename the staging
    directory to ``directory``, delete the old one. At every instant one complete bag is on
    disk: a crash between the two renames leaves the new bag in ``staging`` and the old one in
    the ``.old`` directory (no POSIX call exchanges two directories atomically).
    """
    parent, name = os.path.split(directory)
    old = os.path.join(parent, f'.{name}.old-{os.getpid()}')
    try:
        for entry in os.listdir(directory):
            if not _is_bag_entry(entry) and not os.path.lexists(os.path.join(staging, entry)):
                os.rename(os.path.join(directory, entry), os.path.join(staging, entry))
        if os.path.lexists(old):
            shutil.rmtree(old)
        os.rename(directory, old)
        os.rename(staging, directory)
        _fsync_dir(parent)
    except OSError as exc:
        raise BagError(f'cannot replace {directory} by the new bag in {staging}: '
                       f'{exc.strerror or exc}; the new bag is complete in {staging}') from None
    shutil.rmtree(old, ignore_errors=True)


def unique_directory(directory):
    """``directory``, or ``directory_1``, ``directory_2``, ... : the first that does not exist.

    The chosen directory is created (``mkdir`` is atomic, so two processes starting in the same
    second get different ones) and returned.
    """
    base = os.path.abspath(os.fspath(directory))
    for n in range(10000):
        candidate = base if n == 0 else f'{base}_{n}'
        try:
            os.mkdir(candidate)
            return candidate
        except FileExistsError:
            continue
        except OSError as exc:
            raise BagError(f'cannot create bag directory {candidate}: '
                           f'{exc.strerror or exc}') from None
    raise BagError(f'no free bag directory name like {base}')


class BagWriter:
    """Write an MCAP bag as rosbag2 (Jazzy) does, crash-safe and split into parts on demand.

    Parameters
    ----------
    directory : str or path
        Bag directory; files are ``<dir name>_<index>.mcap``.
    compression : str
        Chunk compression: ``'zstd'``, ``'lz4'`` or ``'none'``.
    chunk_size : int
        A chunk is closed once its messages exceed this many bytes (uncompressed) [bytes].
    chunk_interval : float
        ... or once it spans this much log time or has been open this long (wall clock) [s].
        Call :meth:`flush_if_due` from a timer so a quiet chunk is closed as well.
    max_bag_size : int
        Start the next file once the current one reaches this size on disk; 0: no limit [bytes].
    max_bag_duration : float
        Start the next file when a message is this much later than the file's first; 0: no
        limit [s].
    overwrite : bool
        Replace an existing bag in ``directory``: the new bag is written next to it and replaces
        it only once complete (:meth:`close`); other files in the directory are kept.
    file_stem : str, optional
        Files are ``<file_stem>_<index>.mcap`` (default: the directory's name).

    Raises
    ------
    BagError
        Bad arguments, existing output without ``overwrite``, unwritable directory.
    """

    def __init__(self, directory, compression='zstd', chunk_size=DEFAULT_CHUNK_SIZE,
                 chunk_interval=DEFAULT_CHUNK_INTERVAL, max_bag_size=0, max_bag_duration=0.0,
                 overwrite=False, file_stem=None):
        if compression not in COMPRESSIONS:
            raise BagError(f'compression {compression!r} is not one of zstd, lz4, none')
        if int(chunk_size) <= 0:
            raise BagError(f'chunk_size must be > 0 bytes, got {chunk_size}')
        if not float(chunk_interval) > 0.0:
            raise BagError(f'chunk_interval must be > 0 s, got {chunk_interval}')
        if int(max_bag_size) < 0 or float(max_bag_duration) < 0.0:
            raise BagError('max_bag_size [bytes] and max_bag_duration [s] must be >= 0')
        self.directory = os.path.abspath(os.fspath(directory)).rstrip(os.sep) or os.sep
        self.name = file_stem or os.path.basename(self.directory)
        if os.sep in self.name:
            raise BagError(f'file_stem {file_stem!r} must be a plain name')
        self.compression = 'none' if compression == '' else compression
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration = float(max_bag_duration)
        self.chunk_size = int(chunk_size)
        if self.max_bag_size:
            self.chunk_size = max(4096, min(self.chunk_size, self.max_bag_size // 4))
        self.chunk_interval = float(chunk_interval)
        self._interval_ns = int(self.chunk_interval * 1e9)
        self._max_duration_ns = int(self.max_bag_duration * 1e9)
        self._lock = threading.RLock()
        self._topics = {}
        self._definitions = {}
        self._files = []
        self._channel_ids = {}
        self._schema_ids = {}
        self._stream = None
        self._mcap = None
        self._closed = False
        self._failed = None
        self._split_pending = False
        self._custom_data = {}
        self._reset_chunk()
        self.message_count = 0
        self._dir, self._staging = prepare_directory(self.directory, overwrite)
        self._open_file()

    # -- public API ---------------------------------------------------------------------------
    @property
    def files(self):
        """Absolute paths of the files written so far (the last one is open until close)."""
        return [os.path.join(self._dir, f['path']) for f in self._files]

    @property
    def staging_directory(self):
        """Where the files are written while an existing bag waits to be replaced (or None)."""
        return self._dir if self._staging else None

    @property
    def topics(self):
        """Topic name -> dict(type, offered_qos_yaml, type_hash, count)."""
        with self._lock:
            return {name: dict(t) for name, t in self._topics.items()}

    @property
    def closed(self):
        return self._closed

    def add_topic(self, name, type_name, offered_qos_yaml='', type_hash='', definition=None):
        """Declare a topic (idempotent); its schema is built from the installed ``.msg`` files.

        ``definition`` (ros2msg text) replaces the built one, e.g. to copy a bag whose types are
        not installed here.

        Raises
        ------
        BagError
            Type not installed, bad QoS YAML, or the topic was added with another type.
        """
        with self._lock:
            self._check_open()
            known = self._topics.get(name)
            if known is not None:
                if known['type'] != type_name:
                    raise BagError(f'topic {name} is recorded as {known["type"]}, '
                                   f'not {type_name}')
                return
            pkg, msg = split_type_name(type_name)
            type_name = f'{pkg}/msg/{msg}'
            if definition is None:
                definition = message_definition(type_name)
            load_profiles(offered_qos_yaml)
            known_def = self._definitions.setdefault(type_name, definition)
            if known_def != definition:
                raise BagError(f'type {type_name} was added with another definition')
            self._topics[name] = {'type': type_name, 'offered_qos_yaml': offered_qos_yaml or '',
                                  'type_hash': type_hash or '', 'count': 0}
            self._register(name)

    def set_custom_data(self, key, value):
        """Set one entry of ``custom_data`` in metadata.yaml (rosbag2: string to string)."""
        if not isinstance(key, str) or not isinstance(value, str):
            raise BagError(f'custom_data {key!r}: keys and values must be strings')
        with self._lock:
            self._custom_data[key] = value

    def write(self, topic, data, log_time_ns, publish_time_ns):
        """Append one serialised (CDR) message.

        Parameters
        ----------
        topic : str
            A topic added with :meth:`add_topic`.
        data : bytes
            The CDR bytes as received.
        log_time_ns, publish_time_ns : int
            Receive time and source time [ns].
        """
        with self._lock:
            if self._closed or self._failed is not None:
                self._check_open()
            if self._split_pending or (
                    self._max_duration_ns and self._files[-1]['count']
                    and log_time_ns - self._files[-1]['start'] >= self._max_duration_ns):
                self._split()
            channel_id = self._channel_ids.get(topic)
            if channel_id is None:
                raise BagError(f'topic {topic} was not added to the bag')
            if self._chunk_count and abs(log_time_ns - self._chunk_first) >= self._interval_ns:
                self._flush_chunk()
                if self._split_pending:
                    self._split()
                    channel_id = self._channel_ids[topic]
            self._mcap.add_message(channel_id, log_time_ns, data, publish_time_ns, 0)
            self._account(topic, 1, log_time_ns, log_time_ns)

    def write_many(self, topic, datas, log_times, publish_times):
        """Append several messages of one topic: as many :meth:`write` calls, cheaper.

        Parameters
        ----------
        topic : str
        datas : list of bytes
        log_times, publish_times : list of int
            [ns], one per message.
        """
        if not datas:
            return
        with self._lock:
            if self._closed or self._failed is not None:
                self._check_open()
            if self._channel_ids.get(topic) is None:
                raise BagError(f'topic {topic} was not added to the bag')
            if self._max_duration_ns:   # a file may end inside the batch: one by one
                for data, log_time, publish_time in zip(datas, log_times, publish_times):
                    self.write(topic, data, log_time, publish_time)
                return
            if self._split_pending:
                self._split()
            lo, hi = min(log_times), max(log_times)
            if self._chunk_count and max(hi - self._chunk_first,
                                         self._chunk_first - lo) >= self._interval_ns:
                self._flush_chunk()
                if self._split_pending:
                    self._split()
            self._mcap.add_messages(self._channel_ids[topic], log_times, datas, publish_times)
            self._account(topic, len(datas), lo, hi)

    def _account(self, topic, n, lo, hi):
        f = self._files[-1]
        if f['count']:
            if lo < f['start']:
                f['start'] = lo
            if hi > f['end']:
                f['end'] = hi
        else:
            f['start'], f['end'] = lo, hi
        f['count'] += n
        self._topics[topic]['count'] += n
        self.message_count += n
        if self._chunk_count == 0:
            self._chunk_first = lo
            self._chunk_wall = time.monotonic()
        self._chunk_count += n
        if (self._mcap.chunk_bytes >= self.chunk_size
                or time.monotonic() - self._chunk_wall >= self.chunk_interval):
            self._flush_chunk()

    def flush(self):
        """Close the current chunk now (if it holds messages) and hand it to the OS."""
        with self._lock:
            self._check_open()
            self._flush_chunk()

    def flush_if_due(self):
        """Close the current chunk if it has been open for ``chunk_interval`` (wall clock).

        Returns
        -------
        bool
            True if a chunk was written.
        """
        with self._lock:
            if self._closed or self._failed is not None or not self._chunk_count:
                return False
            if time.monotonic() - self._chunk_wall < self.chunk_interval:
                return False
            self._flush_chunk()
            return True

    def split(self):
        """Finish the current file and continue in the next (``<name>_<i+1>.mcap``)."""
        with self._lock:
            self._check_open()
            self._split()

    def close(self):
        """Finish the file (summary section) and write ``metadata.yaml`` (idempotent).

        After a write error (e.g. disk full) the file is left unfinished and no metadata.yaml
        is written; :func:`hydraulic_axis.bag.reindex.reindex` recovers its complete chunks.

        Raises
        ------
        BagError
            If the file or the metadata could not be written (e.g. disk full).
        """
        with self._lock:
            if self._closed:
                return
            self._closed = True
            error = self._failed
            try:
                self._finish_file()
            except BagError as exc:
                error = error or exc
            if error is None:
                try:
                    write_metadata(self._dir, self.metadata())
                except BagError as exc:
                    error = exc
            if error is not None:
                # the last file is unfinished: no metadata.yaml that would contradict it
                # (``hydraulic-axis reindex`` repairs the bag)
                if self._staging:
                    error = BagError(f'{error}; {self.directory} is left as it was, the '
                                     f'unfinished new bag is in {self._dir}')
                raise error
            if self._staging:
                replace_directory(self._dir, self.directory)
                self._dir, self._staging = self.directory, False

    def metadata(self):
        """The ``metadata.yaml`` mapping of what has been written so far."""
        topics = [dict(name=n, **t) for n, t in self._topics.items()]
        return build_metadata(self._files, topics, self._custom_data)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        stream = getattr(self, '_stream', None)
        if stream is not None and not getattr(self, '_closed', True):
            try:
                stream.close()
            except Exception:  # noqa: BLE001
                pass

    # -- internals ----------------------------------------------------------------------------
    def _check_open(self):
        if self._closed:
            raise BagError(f'bag {self.directory} is closed')
        if self._failed is not None:
            err = BagError(str(self._failed))
            err.errno = self._failed.errno
            raise err

    def _fail(self, exc):
        self._failed = _oserror(self.files[-1] if self._files else self._dir, exc)
        raise self._failed

    def _reset_chunk(self):
        self._chunk_count = 0
        self._chunk_first = 0
        self._chunk_wall = 0.0

    def _open_file(self):
        name = f'{self.name}_{len(self._files)}.mcap'
        path = os.path.join(self._dir, name)
        try:
            self._stream = open(path, 'xb')
        except FileExistsError:
            raise BagError(f'{path} already exists: refusing to overwrite it') from None
        except OSError as exc:
            raise BagError(f'cannot create {path}: {exc.strerror or exc}') from None
        self._files.append({'path': name, 'start': 0, 'end': 0, 'count': 0})
        self._mcap = McapFileWriter(self._stream, COMPRESSIONS[self.compression])
        self._channel_ids = {}
        self._schema_ids = {}
        self._reset_chunk()
        try:
            self._mcap.start(profile='ros2', library=_library())
            for topic in self._topics:
                self._register(topic)
            self._stream.flush()
        except OSError as exc:
            self._fail(exc)

    def _register(self, topic):
        info = self._topics[topic]
        schema_id = self._schema_ids.get(info['type'])
        if schema_id is None:
            definition = self._definitions[info['type']].encode()
            schema_id = self._mcap.register_schema(info['type'], 'ros2msg', definition)
            self._schema_ids[info['type']] = schema_id
        metadata = {'offered_qos_profiles': info['offered_qos_yaml'],
                    'topic_type_hash': info['type_hash']}
        self._channel_ids[topic] = self._mcap.register_channel(topic, 'cdr', schema_id, metadata)

    def _flush_chunk(self):
        if not self._chunk_count:
            return
        try:
            self._mcap.flush_chunk()
            self._stream.flush()
        except OSError as exc:
            self._fail(exc)
        self._reset_chunk()
        if self.max_bag_size and self._stream.tell() >= self.max_bag_size:
            self._split_pending = True

    def _finish_file(self):
        stream, self._stream = self._stream, None
        if stream is None:
            return
        try:
            if self._failed is None:
                self._mcap.flush_chunk()
                # rosbag2's own record (read by `ros2 bag info/play FILE.mcap`): the complete
                # metadata of the bag so far, this file included
                self._mcap.add_metadata(
                    'rosbag2', {'serialized_metadata': dump_metadata(self.metadata())})
                self._mcap.finish()
                stream.flush()
                os.fsync(stream.fileno())
        except OSError as exc:
            self._failed = self._failed or _oserror(self.files[-1], exc)
            raise self._failed from None
        finally:
            self._reset_chunk()
            try:
                stream.close()
            except OSError:
                pass

    def _split(self):
        self._split_pending = False
        try:
            self._finish_file()
            self._open_file()
        except BagError as exc:
            self._failed = self._failed or exc
            raise
