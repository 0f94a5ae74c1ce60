# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The recorder's clocks: sim time as a function of a message's reception or publication time.

:class:`PublicationClock` is what the recorder logs under ``use_sim_time``: the value of the
last ``/clock`` *published* (its source timestamp) no later than the message was published (its
source timestamp), i.e. the simulated time the publisher's world was at when it sent the
message. Under the plant's lockstep that is deterministic: a command answering ``/clock`` t is
published after that ``/clock`` and before the next (the plant publishes the next only once it
has the answer), so it is logged at t, the simulated time from which the plant applies it,
whatever the scheduling. Reception times are not: they depend on the drain and the machine's
load (the log times of issue 29, 4-65 ms after the sync points and different in every run).

:class:`ReceptionClock` maps a reception time onto sim time by interpolating between the two
``/clock`` receptions around it (the recorder's rule before issue 29; kept for its tests and
for tools that want reception times). Pure Python and numpy: no rclpy (tested alone,
test/test_recorder_clock.py).
"""

import bisect

import numpy as np


class ReceptionClock:
    """Sim time as a function of system reception time, from the ``/clock`` receptions.

    Between two ``/clock`` messages received at r0, r1 with values c0 <= c1 the sim time is
    interpolated linearly; before the first it is 0 (an unset node clock), after the last it
    is the last value, and where the clock went backwards it holds c0 until r1.
    """

    KEEP = 4096

    def __init__(self):
        self._recv = []
        self._sim = []
        self._arrays = None

    @property
    def last_reception(self):
        """System time [ns] of the last ``/clock`` reception (-1 before the first)."""
        return self._recv[-1] if self._recv else -1

    def add(self, recv_ns, sim_ns):
        """One ``/clock`` message: its reception time and value [ns]."""
        if self._recv and recv_ns < self._recv[-1]:
            recv_ns = self._recv[-1]
        self._recv.append(recv_ns)
        self._sim.append(sim_ns)
        self._arrays = None
        if len(self._recv) > 2 * self.KEEP:
            del self._recv[:-self.KEEP], self._sim[:-self.KEEP]

    def sim_time(self, recv_ns):
        """Sim time [ns] at system time ``recv_ns`` [ns]."""
        recv, sim = self._recv, self._sim
        k = bisect.bisect_right(recv, recv_ns) - 1
        if k < 0:
            return 0
        if k + 1 >= len(recv):
            return sim[k]
        c0, c1 = sim[k], sim[k + 1]
        span = recv[k + 1] - recv[k]
        if c1 <= c0 or span <= 0:
            return c0
        return c0 + (c1 - c0) * (recv_ns - recv[k]) // span

    def sim_times(self, recv_ns):
        """:meth:`sim_time` of many reception times at once (int64 array [ns])."""
        if len(recv_ns) < 16:   # numpy's fixed cost per call would dominate
            return np.array([self.sim_time(int(x)) for x in recv_ns], dtype=np.int64)
        r = np.asarray(recv_ns, dtype=np.int64)
        if not self._recv:
            return np.zeros(r.shape, dtype=np.int64)
        if self._arrays is None:
            self._arrays = (np.asarray(self._recv, dtype=np.int64),
                            np.asarray(self._sim, dtype=np.int64))
        recv, sim = self._arrays
        k = np.searchsorted(recv, r, side='right') - 1
        inside = (k >= 0) & (k + 1 < recv.size)
        kc = np.clip(k, 0, recv.size - 1)
        c0 = sim[kc]
        out = np.where(k < 0, 0, c0)
        if np.any(inside):
            k0 = kc[inside]
            c0i, c1i = sim[k0], sim[k0 + 1]
            span = recv[k0 + 1] - recv[k0]
            grow = (c1i > c0i) & (span > 0)
            step = np.zeros(k0.size, dtype=np.int64)
            if np.any(grow):
                dc, dr = (c1i - c0i)[grow], (r[inside] - recv[k0])[grow]
                if dc.max() >= 1 << 31 or dr.max() >= 1 << 31:   # exact beyond int64
                    dc = dc.astype(object)
                step[grow] = (dc * dr // span[grow]).astype(np.int64)
            out[inside] = c0i + step
        return out


class PublicationClock:
    """Sim time as a function of a publisher's source timestamp, from the ``/clock`` messages'
    own source timestamps (see the module docstring).

    ``sim_at(source_ns)``: the value of the last ``/clock`` published at or before
    ``source_ns`` (0 before the first); ``strict``: strictly before (``/clock`` itself is
    logged at the simulated time when it was published, the value of the one before it, as
    the in-process tap of ``plant_with_recorder`` logs it). Both need the source timestamps of
    publisher and clock owner from one clock (one machine, or hosts whose clocks agree to
    better than a command round trip).
    """

    KEEP = 1 << 16

    def __init__(self):
        self._src = []
        self._sim = []
        self._arrays = None

    @property
    def last_source(self):
        """Source timestamp [ns] of the newest ``/clock`` received (-1 before the first)."""
        return self._src[-1] if self._src else -1

    def add(self, source_ns, sim_ns):
        """One ``/clock`` message: its source timestamp and value [ns] (in publication order)."""
        if self._src and source_ns < self._src[-1]:
            source_ns = self._src[-1]
        self._src.append(source_ns)
        self._sim.append(sim_ns)
        self._arrays = None
        if len(self._src) > 2 * self.KEEP:
            del self._src[:-self.KEEP], self._sim[:-self.KEEP]

    def sim_at(self, source_ns, strict=False):
        """Sim time [ns] (int64 array) at each of the source timestamps ``source_ns``."""
        s = np.asarray(source_ns, dtype=np.int64)
        if not self._src:
            return np.zeros(s.shape, dtype=np.int64)
        if self._arrays is None:
            self._arrays = (np.asarray(self._src, dtype=np.int64),
                            np.asarray(self._sim, dtype=np.int64))
        src, sim = self._arrays
        k = np.searchsorted(src, s, side='left' if strict else 'right') - 1
        return np.where(k < 0, 0, sim[np.clip(k, 0, src.size - 1)])
