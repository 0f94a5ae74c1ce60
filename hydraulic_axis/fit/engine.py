# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Where the simulations of a fit or sweep run: Dask distributed, local or remote.

Every simulation of a fit (finite-difference Jacobian columns, multi-start runs, population
members of a global search) and of a sweep is independent of the others; :class:`Engine` maps
them onto a Dask cluster:

- default: a :class:`distributed.LocalCluster` on this machine, one single-threaded worker
  process per core (the numba kernel holds the GIL, so threads would not run in parallel);
- ``scheduler='tcp://HOST:PORT'``: a cluster the user already runs (its workers need this
  package installed).

The model kernel is compiled once per worker: a worker plugin imports the kernel and runs one
short simulation when the worker starts (numba's on-disk cache makes that a load, not a
compilation, after the first time on a machine). :meth:`Engine.map` shows a progress bar
(done / total, rate, on stderr).

Nothing finished is lost (doc/cluster.md): every finished task's results go to a
:class:`Journal` as they arrive, and items with a record are not run again (``--resume``);
SIGINT is a flag (:class:`Interrupts`) that every phase looks at (start, submission,
gathering; the caller's writing), so a map returns what finished with ``interrupted`` set; a
lost worker's tasks are run again by the scheduler on the others, and with no worker for
:data:`NO_WORKER_TIMEOUT` the map stops likewise, ``lost`` saying so; ``--scheduler`` is
probed for a Dask handshake before the client connects (:func:`probe_scheduler`).
"""

import hashlib
import json
import logging
import math
import os
from pathlib import Path
import pickle
import signal
import socket
import struct
import sys
import time

from hydraulic_axis import interrupts
from hydraulic_axis.errors import UserError

#: simulations per Dask task when mapping many cheap simulations (scheduler overhead ~1 ms)
DEFAULT_CHUNK = 8
#: a map stops when the cluster has had no worker (or its scheduler no answer) this long [s]
NO_WORKER_TIMEOUT = 20.0
#: how often a waiting map asks the scheduler for its workers [s]
WORKER_CHECK = 1.0
#: how often the loops look at the SIGINT flag [s]
POLL = 0.05
#: --scheduler: the Dask handshake must come within this time [s]
PROBE_TIMEOUT = 5.0
#: --scheduler: then the client's connection
CONNECT_TIMEOUT = '5s'
#: fetching one finished task's results [s] (then the others are looked at, and it again)
FETCH_TIMEOUT = 2.0
#: a scheduler query while gathering [s]
SCHEDULER_TIMEOUT = 5.0
#: closing the client and the LocalCluster [s]
CLOSE_TIMEOUT = 10.0
#: the test hook (:func:`hold`)
HOLD_ENV = 'HYDRAULIC_AXIS_HOLD'
HOLD_LIMIT = 120.0


def warm_up() -> float:
    """Import and compile the kernel in this process; return the time it took [s]."""
    start = time.perf_counter()
    from hydraulic_axis.model import Params, simulate
    simulate(Params(), lambda t: 1.0 if t >= 0.002 else 0.0, 0.005)
    return time.perf_counter() - start


class _WarmUp:
    """Worker plugin: compile the model kernel when a worker starts (see :func:`warm_up`)."""

    name = 'hydraulic_axis_warm_up'

    def setup(self, worker):
        warm_up()

    def teardown(self, worker):
        pass


def dask_setup(worker):
    """Preload of the LocalCluster's worker processes (``preload=[this module]``): SIGINT
    ignored. A Ctrl-C at the terminal goes to the whole process group, these workers with it;
    they would die mid-task and be restarted while the command stops. The command alone takes
    the interrupt and stops them. (Workers of an external cluster are left as they are.)"""
    interrupts.ignore((signal.SIGINT,))


def _make_plugin():
    from distributed import WorkerPlugin

    class WarmUpPlugin(_WarmUp, WorkerPlugin):
        pass
    return WarmUpPlugin()


class MapResult(list):
    """Results of :meth:`Engine.map` in input order; ``None`` where a task did not finish.

    ``interrupted``: stopped early, by SIGINT or, with ``lost`` saying so, because the cluster
    had no worker (or no scheduler) for :data:`NO_WORKER_TIMEOUT`; ``resumed``: entries taken
    from the journal instead of run.
    """

    interrupted = False
    lost = ''
    resumed = 0
    errors = ()

    @property
    def done(self) -> int:
        return sum(r is not None for r in self)


class Progress:
    """A one-line progress bar on a stream: ``label  [####....]  done/total  rate/s``."""

    def __init__(self, label, total, unit='sims', stream=None, enabled=True, width=30):
        self.label, self.total, self.unit = label, total, unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self.done = 0
        self.status = ''
        self.start = time.perf_counter()
        self._last = 0.0
        self.is_tty = hasattr(self.stream, 'isatty') and self.stream.isatty()

    def rate(self) -> float:
        elapsed = time.perf_counter() - self.start
        return self.done / elapsed if elapsed > 0 else math.nan

    def text(self) -> str:
        if self.total is None:
            extra = f', {self.status}' if self.status else ''
            return f'{self.label}: {self.done} {self.unit}, {self.rate():.1f} {self.unit}/s{extra}'
        frac = self.done / self.total if self.total else 1.0
        filled = int(round(frac * self.width))
        return (f'{self.label} [{"#" * filled}{"." * (self.width - filled)}] '
                f'{self.done}/{self.total} {self.unit} ({100 * frac:.0f} %), '
                f'{self.rate():.1f} {self.unit}/s')

    def update(self, n=1, force=False) -> None:
        self.done += n
        if not self.enabled:
            return
        now = time.perf_counter()
        finished = self.total is not None and self.done >= self.total
        if not force and now - self._last < (0.2 if self.is_tty else 5.0) and not finished:
            return
        self._last = now
        end = '\r' if self.is_tty and not finished else '\n'
        print(self.text(), end=end, file=self.stream, flush=True)

    def close(self, note='') -> None:
        if self.enabled:
            print(self.text() + (f' {note}' if note else ''), file=self.stream, flush=True)


def _run_chunk(func, items, shared):
    return [func(item, shared) for item in items]


def _identity(obj):
    return obj


class Interrupts:
    """SIGINT during a run, taken as a request to stop: a flag, not an exception.

    Installed explicitly (``signal.signal``), so that a run started with SIGINT ignored (a
    background job of a non-interactive shell: ``make test &``, a CI runner) still stops on
    ``kill -INT``; Python would otherwise keep the inherited SIG_IGN and the signal would be
    lost. The first SIGINT sets :attr:`requested` (a plain attribute: the handler takes no lock,
    which the interrupted main thread might hold); the run's loops poll it (every :data:`POLL`
    s), stop submitting and gathering, and the caller writes what finished. A
    second SIGINT raises KeyboardInterrupt at once (what finished is in the journal). In a
    thread other than the main one (signals go to the main thread only) nothing is installed.
    """

    def __init__(self):
        self.requested = False
        self.count = 0
        self._previous = None
        self._installed = False

    def _handler(self, signum, frame):
        self.count += 1
        self.requested = True
        if self.count > 1:
            raise KeyboardInterrupt

    def wait(self, timeout) -> bool:
        """Sleep until SIGINT came or ``timeout`` [s] passed; whether it came."""
        deadline = time.monotonic() + timeout
        while not self.requested and time.monotonic() < deadline:
            time.sleep(min(POLL, max(0.0, deadline - time.monotonic())))
        return self.requested

    def install(self):
        if not self._installed:
            self._previous = interrupts.handle((signal.SIGINT,), self._handler)
            self._installed = bool(self._previous)
        return self

    def uninstall(self):
        if self._installed:
            interrupts.restore({sig: handler if handler is not None
                                else signal.default_int_handler
                                for sig, handler in self._previous.items()})
            self._installed = False

    def __enter__(self):
        return self.install()

    def __exit__(self, *exc):
        self.uninstall()


def hold(phase, interrupts) -> None:
    """Test hook: with ``$HYDRAULIC_AXIS_HOLD`` = ``phase``, say so on stderr and wait (at most
    :data:`HOLD_LIMIT` s) for SIGINT, so that a test interrupts exactly this phase of a run.

    Phases: ``start`` (a LocalCluster's scheduler and workers are up, the client not yet
    connected; for ``--scheduler``: the address probed, not yet connected), ``submit`` (the
    first task submitted), ``gather`` (the first task's results in the journal), ``write``
    (the last simulation done, nothing written yet).
    """
    if interrupts is None or os.environ.get(HOLD_ENV) != phase:
        return
    print(f'hold: {phase} (waiting for SIGINT, ${HOLD_ENV})', file=sys.stderr, flush=True)
    interrupts.wait(HOLD_LIMIT)


def probe_scheduler(address, timeout=PROBE_TIMEOUT) -> None:
    """Raise UserError unless a Dask server answers at ``tcp://HOST:PORT`` within ``timeout``.

    A Dask server writes its handshake as soon as it accepts a connection: an 8-byte
    little-endian length and that many bytes of frames. Something else listening (a plain TCP
    server that says nothing, an HTTP server waiting for a request) sends nothing or something
    else; connecting the Dask client to it would hang or read its bytes as a frame length
    (``MemoryError`` for 3 EiB), so it is checked here first, on a plain socket.
    """
    where = f'--scheduler {address}'
    hostport = address[len('tcp://'):]
    host, sep, port = hostport.rpartition(':')
    host = host.strip('[]')
    try:
        port = int(port)
    except ValueError:
        port = -1
    if not sep or not host or not 0 < port < 65536:
        raise UserError(f'{where}: expected tcp://HOST:PORT')
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except socket.timeout:
        raise UserError(f'{where}: no answer within {timeout:g} s (is the host reachable?)') \
            from None
    except OSError as exc:
        raise UserError(f'{where}: cannot connect ({exc.strerror or exc}); is a Dask '
                        f'scheduler running there?') from None
    data = b''
    try:
        while len(data) < 8:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            sock.settimeout(left)
            try:
                part = sock.recv(8 - len(data))
            except socket.timeout:
                break
            except OSError:
                part = b''
            if not part:
                break
            data += part
    finally:
        sock.close()
    if len(data) < 8:
        said = f'sent only {data!r} and ' if data else ''
        raise UserError(f'{where}: something is listening but it is not a Dask scheduler (it '
                        f'{said}sent no Dask handshake within {timeout:g} s)')
    (nbytes,) = struct.unpack('<Q', data)
    if not 0 < nbytes <= 1 << 20:
        raise UserError(f'{where}: something is listening but it is not a Dask scheduler (it '
                        f'answered {data!r}, not a Dask handshake)')


def check_scheduler(address) -> str:
    """``--scheduler``: the address if it has a known scheme and, for tcp://, a Dask server
    answers there (:func:`probe_scheduler`); else UserError. Commands call it first, before
    reading their inputs, so that a wrong address is reported within seconds."""
    address = str(address)
    if not address.startswith(('tcp://', 'tls://', 'inproc://', 'ws://')):
        raise UserError(f'--scheduler {address!r}: expected tcp://HOST:PORT')
    if address.startswith('tcp://'):
        probe_scheduler(address)
    return address


class Journal:
    """Every finished simulation on disk as it completes: an append-only file of JSON lines.

    Line 1 is :data:`MAGIC`; then one record per line, ``{"key": HEX, "value": V}``: ``key``
    is the SHA-256 of the mapped function's name and its item (:func:`item_key`), ``V`` the
    result in the tagged JSON of :func:`to_json_value` (numbers, strings, lists, tuples,
    dicts and numpy arrays and scalars as dtype, shape and the raw bytes; nothing that can
    carry code: reading a journal only ever builds data). Each record is flushed when its
    task's results arrive, so a run killed at any moment (SIGKILL) loses only what was still
    running; a record cut short by the kill (no newline at its end, or not JSON) is dropped
    and cut off when the journal is opened again. ``--resume DIR`` opens it and runs only the
    items without a record. A journal of the pickle format of earlier versions
    (``journal.pkl``) is refused, never unpickled.
    """

    MAGIC = b'hydraulic_axis journal 2 (JSON lines)\n'
    #: the first line of the pickle journals of earlier versions (refused)
    PICKLE_MAGIC = b'hydraulic_axis journal 1\n'

    def __init__(self, path, fresh=False):
        self.path = Path(path)
        self.done = {}
        good = 0
        if not fresh and self.path.exists():
            good = self._load()
        if good == 0:
            self.file = open(self.path, 'wb')
            self.file.write(self.MAGIC)
            self.file.flush()
        else:
            self.file = open(self.path, 'r+b')
            self.file.truncate(good)
            self.file.seek(good)

    def _load(self) -> int:
        data = self.path.read_bytes()
        if not data.startswith(self.MAGIC):
            if not data:
                return 0
            if data.startswith(self.PICKLE_MAGIC):
                raise UserError(f'{self.path}: a journal in the pickle format of earlier '
                                f'versions; not read (unpickling a file can run any code); '
                                f'start the run again without --resume')
            raise UserError(f'{self.path}: not a journal of hydraulic-axis fit / sweep')
        pos = len(self.MAGIC)
        while True:
            end = data.find(b'\n', pos)
            if end < 0:  # a record torn by a kill (or nothing more)
                break
            try:
                record = json.loads(data[pos:end].decode('utf-8'))
                key = bytes.fromhex(record['key'])
                value = from_json_value(record['value'])
            except (ValueError, KeyError, TypeError):  # torn: what follows cannot be trusted
                break
            self.done[key] = value
            pos = end + 1
        return pos

    def add(self, key, value) -> None:
        line = json.dumps({'key': key.hex(), 'value': to_json_value(value)},
                          separators=(',', ':'))
        self.file.write(line.encode('utf-8') + b'\n')
        self.file.flush()
        self.done[key] = value

    def close(self) -> None:
        if not self.file.closed:
            self.file.close()

    @classmethod
    def read(cls, path) -> dict:
        """The records of the journal at ``path`` (key -> result), the file left as it is."""
        journal = cls.__new__(cls)
        journal.path, journal.done = Path(path), {}
        if journal.path.exists():
            journal._load()
        return journal.done


def to_json_value(value):
    """``value`` as JSON data that :func:`from_json_value` turns back into an equal value of
    the same types: None, bool, int, float (NaN and infinities included), str, bytes, list,
    tuple, dict (any of these as keys) and numpy arrays and scalars of a numeric, bool or
    string dtype (bit for bit). Anything else: TypeError (a journal holds data only)."""
    import numpy as np
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.generic):
        return {'$np': _array_json(np.asarray(value)), 'scalar': True}
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else {'$float': repr(value)}
    if isinstance(value, list):
        return [to_json_value(v) for v in value]
    if isinstance(value, tuple):
        return {'$tuple': [to_json_value(v) for v in value]}
    if isinstance(value, dict):
        return {'$dict': [[to_json_value(k), to_json_value(v)] for k, v in value.items()]}
    if isinstance(value, bytes):
        return {'$bytes': value.hex()}
    if isinstance(value, np.ndarray):
        return {'$np': _array_json(value), 'scalar': False}
    raise TypeError(f'a journal record cannot hold a {type(value).__name__}')


def _array_json(array):
    import base64

    import numpy as np
    if array.dtype.kind not in 'biufcSU':
        raise TypeError(f'a journal record cannot hold an array of dtype {array.dtype}')
    return {'dtype': array.dtype.str, 'shape': list(array.shape),
            'data': base64.b64encode(np.ascontiguousarray(array).tobytes()).decode('ascii')}


def from_json_value(data):
    """The value :func:`to_json_value` encoded (only data types are ever built)."""
    import base64

    import numpy as np
    if isinstance(data, list):
        return [from_json_value(v) for v in data]
    if not isinstance(data, dict):
        return data
    if '$float' in data:
        return float(data['$float'])
    if '$tuple' in data:
        return tuple(from_json_value(v) for v in data['$tuple'])
    if '$dict' in data:
        return {from_json_value(k): from_json_value(v) for k, v in data['$dict']}
    if '$bytes' in data:
        return bytes.fromhex(data['$bytes'])
    if '$np' in data:
        spec = data['$np']
        dtype = np.dtype(spec['dtype'])
        if dtype.kind not in 'biufcSU':
            raise ValueError(f'journal: dtype {dtype} is not data')
        array = np.frombuffer(base64.b64decode(spec['data']), dtype=dtype).reshape(spec['shape'])
        return array[()] if data.get('scalar') else array.copy()
    raise ValueError(f'journal: unknown record element {sorted(data)}')


def item_key(func, item, shared_digest=b'') -> bytes:
    """The journal key of ``func(item, shared)``: SHA-256 of the function's name, the item and
    the digest of ``shared`` (:func:`content_digest`): the same point of two fit stages (other
    residuals, another shared problem) is two simulations, not one."""
    blob = pickle.dumps((func.__module__, func.__qualname__, item, shared_digest), protocol=4)
    return hashlib.sha256(blob).digest()


def content_digest(obj) -> bytes:
    """SHA-256 of ``obj``'s pickle (cloudpickle where plain pickle cannot); b'' for None."""
    if obj is None:
        return b''
    try:
        blob = pickle.dumps(obj, protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        import cloudpickle
        blob = cloudpickle.dumps(obj, protocol=4)
    return hashlib.sha256(blob).digest()


def _quiet(client) -> None:
    """What a fetch abandoned after :data:`FETCH_TIMEOUT` (its worker lost meanwhile) leaves
    behind is not shown: the client's warning ``Couldn't gather 1 keys, rescheduling`` and, on
    its event loop, ``Task exception was never retrieved`` for the gather's ``AllExit`` (or a
    closed connection). The engine handles both (the task is fetched again once recomputed);
    anything else still goes to the loop's default handler."""
    from distributed.client import AllExit
    from distributed.comm import CommClosedError
    logging.getLogger('distributed.client').setLevel(logging.ERROR)

    def handler(loop, context):
        if isinstance(context.get('exception'), (AllExit, CommClosedError)):
            return
        loop.default_exception_handler(context)
    client.loop.asyncio_loop.set_exception_handler(handler)


class Engine:
    """A Dask client on a LocalCluster (default) or on ``scheduler``; use as a context manager.

    Parameters
    ----------
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running Dask scheduler; default: start a LocalCluster.
    workers : int, optional
        Worker processes of the LocalCluster (default: one per core).
    progress : bool
        Show a progress bar on stderr.
    interrupts : Interrupts, optional
        The run's SIGINT flag (default: one installed while the engine is open).
    journal : Journal, optional
        Where finished simulations are written as they complete and found again.
    no_worker_timeout : float
        Stop a map when the cluster has had no worker (or no scheduler) this long [s].
    """

    def __init__(self, scheduler=None, workers=None, progress=True, interrupts=None,
                 journal=None, no_worker_timeout=None):
        if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
            raise UserError(f'--workers: expected an integer >= 1, got {workers!r}')
        self.scheduler = scheduler
        self.n_workers = int(workers) if workers else (os.cpu_count() or 1)
        self.progress = progress
        self.client = None
        self.cluster = None
        self._own_interrupts = interrupts is None
        self.interrupts = interrupts or Interrupts()
        self.journal = journal
        self._shared = {}   # id(what scatter returned) -> (it, content digest of the object)
        self.no_worker_timeout = float(no_worker_timeout or NO_WORKER_TIMEOUT)
        self.lost = ''
        self.start_time = math.nan

    def __enter__(self):
        self.interrupts.install()
        started = time.perf_counter()
        try:
            self._start()
        except BaseException:
            self.close()
            raise
        self.start_time = time.perf_counter() - started
        return self

    def _start(self):
        from distributed import Client, LocalCluster
        stop = self.interrupts
        if self.scheduler:
            address = check_scheduler(self.scheduler)
            hold('start', stop)
            if stop.requested:
                return
            try:
                self.client = Client(address, timeout=CONNECT_TIMEOUT)
            except (OSError, TimeoutError) as exc:
                raise UserError(f'--scheduler {address}: cannot connect ({exc})') from None
        else:
            # workers' logs below CRITICAL not shown: what matters comes back with the
            # futures, and a worker whose scheduler stops first (an interrupted run) logs its
            # failed heartbeat as an ERROR with a traceback
            self.cluster = LocalCluster(n_workers=self.n_workers, threads_per_worker=1,
                                        processes=True, dashboard_address=None,
                                        host='127.0.0.1', silence_logs=logging.CRITICAL,
                                        preload=[__name__],
                                        # its HTTP routes (health, metrics) on a free port:
                                        # 8787, the default, may be another cluster's
                                        scheduler_kwargs={'dashboard': False,
                                                          'dashboard_address': '127.0.0.1:0'})
            hold('start', stop)
            if stop.requested:
                return
            self.client = Client(self.cluster)
        _quiet(self.client)
        if not stop.requested:
            self.client.register_plugin(_make_plugin())

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self.cluster is not None:
            # our own scheduler, stopping with tasks still assigned (an interrupted map) logs
            # CRITICAL "Closed comm ... while trying to write" for each message it can no
            # longer send to the client closing with it: not a problem, nothing to show
            logging.getLogger('distributed.scheduler').setLevel(logging.CRITICAL + 1)
        if self.client is not None:
            try:
                self.client.close(timeout=CLOSE_TIMEOUT)
            except (OSError, TimeoutError):
                pass
            self.client = None
        if self.cluster is not None:
            try:
                self.cluster.close(timeout=CLOSE_TIMEOUT)
            except (OSError, TimeoutError):
                pass
            self.cluster = None
        if self._own_interrupts:
            self.interrupts.uninstall()

    @property
    def worker_count(self) -> int:
        return len(self.client.scheduler_info(n_workers=-1)['workers']) if self.client else 0

    def _alive_workers(self) -> int:
        """Workers the scheduler knows; -1 when the scheduler does not answer."""
        try:
            return len(self.client.sync(self.client.scheduler.ncores,
                                        callback_timeout=SCHEDULER_TIMEOUT))
        except (OSError, TimeoutError):
            return -1

    def progress_bar(self, label, total=None, unit='sims') -> Progress:
        """A bar to pass to several :meth:`map` calls (``total`` None: count and rate only)."""
        return Progress(label, total, unit, enabled=self.progress)

    def scatter(self, obj):
        """``obj`` on the cluster, once; pass the returned future to :meth:`map`.

        A task returning ``obj`` rather than ``client.scatter``: the scheduler keeps the task,
        so when the worker holding ``obj`` is lost it is computed again on another worker
        (scattered data would be lost, and every task needing it cancelled).
        """
        digest = content_digest(obj) if self.journal is not None else b''
        shared = obj if self.client is None else self.client.submit(_identity, obj, pure=False)
        self._shared[id(shared)] = (shared, digest)
        return shared

    def _shared_digest(self, shared) -> bytes:
        entry = self._shared.get(id(shared))
        if entry is not None and entry[0] is shared:
            return entry[1]
        return content_digest(shared)

    def map(self, func, items, shared=None, label='simulations', chunk=DEFAULT_CHUNK,
            unit='sims', bar=None) -> MapResult:
        """``[func(item, shared) for item in items]`` on the cluster, in input order.

        ``func`` must be a picklable module-level function; ``shared`` (a value or a future
        from :meth:`scatter`) is passed to every call. Items are grouped ``chunk`` per task.
        Items with a record in the journal are not run again; every finished task's results
        go to the journal as they arrive. On SIGINT (:class:`Interrupts`) submission and
        gathering stop, the tasks left are released and the result (finished entries filled,
        the others None) has ``interrupted = True``; with no worker (or no scheduler) for
        ``no_worker_timeout`` s likewise, and ``lost`` says so. A task lost with its worker
        is run again by the scheduler on another worker. An exception in a task is re-raised.
        ``bar``: a running :class:`Progress` to count into (default: a new bar over this
        call's items).
        """
        items = list(items)
        result = MapResult([None] * len(items))
        if not items:
            return result
        bar = bar or Progress(label, len(items), unit, enabled=self.progress)
        keys = None
        if self.journal is not None:
            digest = self._shared_digest(shared)
            keys = [item_key(func, item, digest) for item in items]
        todo = list(range(len(items)))
        if keys is not None:
            todo = []
            for i, key in enumerate(keys):
                if key in self.journal.done:
                    result[i] = self.journal.done[key]
                else:
                    todo.append(i)
            result.resumed = len(items) - len(todo)
            if result.resumed:
                bar.update(result.resumed)
        if not todo:
            return result
        if self.interrupts.requested or self.lost or self.client is None:
            result.interrupted, result.lost = True, self.lost
            return result
        self._gather(func, items, keys, todo, shared, max(1, int(chunk)), bar, result)
        if result.lost:
            bar.close(f'stopped: {result.lost}')
        elif result.interrupted:
            bar.close('interrupted: kept the finished results')
        return result

    def _gather(self, func, items, keys, todo, shared, chunk, bar, result):
        from concurrent.futures import CancelledError

        from distributed import as_completed
        stop = self.interrupts
        groups = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
        futures = {}
        # as_completed only tracks completion: with its results fetched by its own tasks, a
        # client closing while they run would log their CommClosedError tracebacks
        ac = as_completed(loop=self.client.loop)

        def take(future):
            try:  # bounded: the worker holding the result may be lost meanwhile (recomputed)
                values = future.result(timeout=FETCH_TIMEOUT)
            except TimeoutError:
                ac.add(future)
                return False
            except CancelledError as exc:  # cancelled by the scheduler: not run
                futures.pop(future)
                result.lost = result.lost or f'a task was cancelled by the scheduler ({exc})'
                return False
            group = futures.pop(future)
            for index, value in zip(group, values):
                result[index] = value
                if keys is not None:
                    self.journal.add(keys[index], value)
            bar.update(len(values))
            return True

        first = True
        for group in groups:
            if stop.requested:
                break
            future = self.client.submit(_run_chunk, func, [items[i] for i in group], shared,
                                        pure=False)
            futures[future] = group
            ac.add(future)
            if first:
                hold('submit', stop)
                first = False
        first = True
        next_check = time.monotonic() + WORKER_CHECK
        no_worker_since = None
        while futures and not stop.requested:
            if ac.has_ready():
                if take(next(ac)) and first:
                    hold('gather', stop)
                    first = False
                continue
            time.sleep(POLL)
            now = time.monotonic()
            if now < next_check:
                continue
            next_check = now + WORKER_CHECK
            alive = self._alive_workers()
            if alive > 0:
                no_worker_since = None
                continue
            no_worker_since = no_worker_since or now
            if now - no_worker_since >= self.no_worker_timeout:
                self.lost = (f'no Dask worker for {self.no_worker_timeout:g} s' if alive == 0
                             else f'the Dask scheduler did not answer for '
                             f'{self.no_worker_timeout:g} s')
                result.lost = self.lost
                break
        while ac.has_ready() and not self.lost:  # finished while we stopped: keep them too
            take(next(ac))
        result.interrupted = bool(stop.requested or result.lost)
        for future in futures:
            future.release()
