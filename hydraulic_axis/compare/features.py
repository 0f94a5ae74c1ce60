# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Features of one extension stroke, aligned on the valve-opening edge.

Events (all times on the trace's own clock, found with linear interpolation between samples so
that they do not move with the sample rate):

``t_open`` (valve-opening edge)
    From the command (``edge='valve'``): the first upward crossing of half the largest
    ``|valve|`` of the record (a step of the held command: the first sample with the new
    value; a ramp: interpolated). From the pressure rise (``edge='pressure'``, used when there is
    no command): the first crossing of ``p_A`` above its initial level (median of the first
    50 ms) plus 2 bar; this lags the command by the valve's opening and the chamber's
    compression (a few ms).
``t_close`` (valve-closing edge)
    The next downward crossing of the same level; from the pressure rise, or when the command
    stays open, ``t_open`` plus the programme's on-time (``on_time_s``, 1 s in the paper).
``t_end`` (end stop)
    From the position (``end='position'``): the first time after ``t_open`` that ``x`` comes
    within max(0.2 mm, 0.1 % of the travel) of its largest value before ``t_close``, provided it
    stays there until ``t_close`` and for at least 5 ms (slower than 0.04 m/s: at rest).
    From the pressure (``end='pressure'``): in
    [t_open + 0.1 s, t_close], the first crossing of ``p_lo + 0.1 (p_hi - p_lo)``, ``p_lo`` the
    median and ``p_hi`` the maximum of ``p_A`` there; needs ``p_hi - p_lo`` >= 20 bar and the
    crossing at least 5 ms before ``t_close``. No end
    stop before ``t_close``: the stroke is taken to end at ``t_close`` and the end features are
    absent (NaN).

With ``T = t_end - t_open`` (or ``t_close - t_open`` without end stop):

``p_a_peak_bar``, ``p_b_peak_bar`` (breakaway peak)
    Largest value in [t_open, t_open + 0.25 T], refined by a parabola through the largest
    sample and its neighbours.
``p_a_motion_bar``, ``p_b_motion_bar``, ``flow_a_lpm``, ``flow_b_lpm``, ``velocity_mps``
    Median over the steady part of the stroke, [t_open + 0.25 T, t_open + 0.9 T]. Flows are the
    valve port flows (into A, out of B) in l/min. The velocity is the median of ``v``, or the
    least-squares slope of ``x`` without ``v``; without flow (or motion) signals these are NaN.
``p_a_end_bar``, ``p_b_end_bar`` (after the end stop)
    Median over the second half of [t_end, t_close] (the valve still open, the piston at rest).
``end_stop_time_s``
    ``t_end - t_open + valve_open_s``: the end stop on the paper's time line, where the valve
    opens at ``valve_open_s`` = 1 s.
"""

import dataclasses
import math

import numpy as np

from hydraulic_axis.errors import UserError

BAR = 1e5
LPM = 1e-3 / 60.0

#: feature name -> unit (the order is the report's)
FEATURES = {
    'p_a_peak_bar': 'bar',
    'p_b_peak_bar': 'bar',
    'p_a_motion_bar': 'bar',
    'p_b_motion_bar': 'bar',
    'p_a_end_bar': 'bar',
    'p_b_end_bar': 'bar',
    'flow_a_lpm': 'l/min',
    'flow_b_lpm': 'l/min',
    'velocity_mps': 'm/s',
    'end_stop_time_s': 's',
}

EDGE_RISE = 2.0 * BAR
BASELINE_S = 0.05
PEAK_FRACTION = 0.25
MOTION_END_FRACTION = 0.9
SETTLE_S = 0.1
END_RISE_FRACTION = 0.1
END_MIN_SPAN = 20.0 * BAR
MIN_REST_S = 5e-3


@dataclasses.dataclass
class Events:
    """Where the stroke's phases are, on the trace's clock [s], and how they were found."""

    t_open: float
    t_close: float
    t_end: float
    edge_method: str
    end_method: str
    valve_open_s: float

    @property
    def stroke_end(self) -> float:
        return self.t_end if math.isfinite(self.t_end) else self.t_close

    def window(self, name):
        """(start, stop) [s] of ``'peak'``, ``'motion'`` or ``'end'`` on the trace's clock."""
        span = self.stroke_end - self.t_open
        if name == 'peak':
            return self.t_open, self.t_open + PEAK_FRACTION * span
        if name == 'motion':
            return (self.t_open + PEAK_FRACTION * span,
                    self.t_open + MOTION_END_FRACTION * span)
        if name == 'end':
            if not math.isfinite(self.t_end):
                return math.nan, math.nan
            return self.t_end + 0.5 * (self.t_close - self.t_end), self.t_close
        raise KeyError(name)

    def to_paper_time(self, t):
        """Map trace times [s] onto the paper's time line (valve opening at ``valve_open_s``)."""
        return np.asarray(t) - self.t_open + self.valve_open_s


@dataclasses.dataclass
class FeatureSet:
    """The features (name -> value in the unit of :data:`FEATURES`, NaN if absent) and events."""

    values: dict
    events: Events
    peak_times: dict


def _crossing(t, y, level, start_index=0, rising=True, step=math.inf):
    """Time of the first crossing of ``level`` at or after ``start_index``.

    Linear interpolation between the two samples around the crossing, unless ``y`` jumps by at
    least ``step`` between them: a held (stepped) signal such as a valve command, whose switch
    is stamped on the first sample that carries the new value.
    """
    y = y[start_index:]
    above = y >= level if rising else y < level
    hits = np.flatnonzero(above[1:] & ~above[:-1]) + 1
    if hits.size == 0:
        return math.nan
    k = hits[0] + start_index
    t0, t1, y0, y1 = t[k - 1], t[k], y[hits[0] - 1], y[hits[0]]
    if y1 == y0 or abs(y1 - y0) >= step:
        return float(t1)
    return float(t0 + (level - y0) * (t1 - t0) / (y1 - y0))


def find_opening(trace, edge='auto', on_time_s=1.0):
    """(t_open, t_close, method) of the first valve opening; UserError if there is none."""
    t = trace.t
    if edge == 'auto':
        edge = 'valve' if trace.has('valve') else 'pressure'
    if edge == 'valve':
        if not trace.has('valve'):
            raise UserError(f'{trace.source}: no valve command recorded to find the opening edge')
        u = np.abs(trace['valve'])
        amplitude = float(u.max())
        if amplitude < 1e-3:
            raise UserError(f'{trace.source}: no valve-opening edge found: the valve command '
                            f'never leaves 0')
        level = 0.5 * amplitude
        if u[0] >= level:
            raise UserError(f'{trace.source}: no valve-opening edge found: the valve is already '
                            f'open at the first sample (t = {t[0]:g} s)')
        t_open = _crossing(t, u, level, step=level)
        k = int(np.searchsorted(t, t_open))
        t_close = _crossing(t, u, level, start_index=k, rising=False, step=level)
        if not math.isfinite(t_close):
            t_close = min(t_open + on_time_s, float(t[-1]))
        return t_open, t_close, 'valve'
    p_a = trace['p_a']
    base = float(np.median(p_a[t <= t[0] + BASELINE_S])) if np.any(
        t <= t[0] + BASELINE_S) else float(p_a[0])
    first = max(int(np.searchsorted(t, t[0] + BASELINE_S)), 1)
    t_open = _crossing(t, p_a, base + EDGE_RISE, start_index=first - 1)
    if not math.isfinite(t_open):
        raise UserError(f'{trace.source}: no valve-opening edge found: p_A never rises '
                        f'{EDGE_RISE / BAR:g} bar above its initial {base / BAR:.2f} bar '
                        f'(and there is no valve command)')
    return t_open, min(t_open + on_time_s, float(t[-1])), 'pressure'


def find_end_stop(trace, t_open, t_close, end='auto'):
    """(t_end, method); t_end is NaN when the piston does not reach an end stop while open."""
    t = trace.t
    if end == 'auto':
        end = 'position' if trace.has('x') else 'pressure'
    i0, i1 = np.searchsorted(t, [t_open, t_close])
    i1 = min(int(i1), t.size)
    if i1 - i0 < 3:
        return math.nan, end
    if end == 'position':
        x = trace['x']
        seg = x[i0:i1]
        top = float(seg.max())
        travel = top - float(x[i0])
        if travel < 1e-3:
            return math.nan, end
        level = top - max(2e-4, 1e-3 * travel)
        t_end = _crossing(t, x, level, start_index=max(int(i0) - 1, 0))
        k = int(np.searchsorted(t, t_end))
        if not math.isfinite(t_end) or t_end > t_close - MIN_REST_S or np.any(x[k:i1] < level):
            return math.nan, end
        return t_end, end
    p_a = trace['p_a']
    j0 = int(np.searchsorted(t, t_open + SETTLE_S))
    if i1 - j0 < 3:
        return math.nan, end
    seg = p_a[j0:i1]
    p_lo, p_hi = float(np.median(seg)), float(seg.max())
    if p_hi - p_lo < END_MIN_SPAN:
        return math.nan, end
    t_end = _crossing(t, p_a, p_lo + END_RISE_FRACTION * (p_hi - p_lo), start_index=j0)
    if not math.isfinite(t_end) or t_end > t_close - MIN_REST_S:
        return math.nan, end
    return t_end, end


def _mask(t, a, b):
    m = (t >= a) & (t <= b)
    return m


def _median(t, y, a, b):
    m = _mask(t, a, b)
    return float(np.median(y[m])) if np.count_nonzero(m) >= 2 else math.nan


def _peak(t, y, a, b):
    m = np.flatnonzero(_mask(t, a, b))
    if m.size == 0:
        return math.nan, math.nan
    k = int(m[np.argmax(y[m])])
    if 0 < k < y.size - 1 and m[0] < k < m[-1]:
        y0, y1, y2 = y[k - 1], y[k], y[k + 1]
        denom = y0 - 2.0 * y1 + y2
        if denom < 0:
            d = 0.5 * (y0 - y2) / denom
            h = 0.5 * (t[k + 1] - t[k - 1])
            return float(y1 - 0.25 * (y0 - y2) * d), float(t[k] + d * h)
    return float(y[k]), float(t[k])


def extract(trace, edge='auto', end='auto', valve_open_s=1.0, on_time_s=1.0) -> FeatureSet:
    """Extract the features of the first extension stroke of ``trace`` (see module docstring).

    Parameters
    ----------
    trace : Recording
        SI units; needs ``p_a`` and ``p_b``.
    edge : {'auto', 'valve', 'pressure'}
        How to find the opening edge (auto: the command if recorded).
    end : {'auto', 'position', 'pressure'}
        How to find the end stop (auto: the position if recorded).
    valve_open_s : float
        Opening time on the paper's time line [s] (``end_stop_time_s`` is reported on it).
    on_time_s : float
        Programmed on-time [s], used when the closing edge is not recorded.
    """
    t = trace.t
    t_open, t_close, edge_method = find_opening(trace, edge, on_time_s)
    t_end, end_method = find_end_stop(trace, t_open, t_close, end)
    events = Events(t_open, t_close, t_end, edge_method, end_method, valve_open_s)
    pa, pb = trace['p_a'], trace['p_b']
    values, peak_times = {}, {}
    a, b = events.window('peak')
    values['p_a_peak_bar'], peak_times['p_a'] = _peak(t, pa, a, b)
    values['p_b_peak_bar'], peak_times['p_b'] = _peak(t, pb, a, b)
    values['p_a_peak_bar'] /= BAR
    values['p_b_peak_bar'] /= BAR
    a, b = events.window('motion')
    values['p_a_motion_bar'] = _median(t, pa, a, b) / BAR
    values['p_b_motion_bar'] = _median(t, pb, a, b) / BAR
    values['flow_a_lpm'] = (_median(t, trace['q_a'], a, b) / LPM if trace.has('q_a')
                            else math.nan)
    values['flow_b_lpm'] = (_median(t, trace['q_b'], a, b) / LPM if trace.has('q_b')
                            else math.nan)
    if trace.has('v'):
        values['velocity_mps'] = _median(t, trace['v'], a, b)
    elif trace.has('x'):
        m = _mask(t, a, b)
        values['velocity_mps'] = (float(np.polyfit(t[m], trace['x'][m], 1)[0])
                                  if np.count_nonzero(m) >= 3 else math.nan)
    else:
        values['velocity_mps'] = math.nan
    a, b = events.window('end')
    if math.isfinite(a):
        values['p_a_end_bar'] = _median(t, pa, a, b) / BAR
        values['p_b_end_bar'] = _median(t, pb, a, b) / BAR
    else:
        values['p_a_end_bar'] = values['p_b_end_bar'] = math.nan
    values['end_stop_time_s'] = (t_end - t_open + valve_open_s if math.isfinite(t_end)
                                 else math.nan)
    return FeatureSet({name: values[name] for name in FEATURES}, events, peak_times)
