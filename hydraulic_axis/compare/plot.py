# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``comparison.png``: simulated vs. measured p_A and p_B, like the paper's Figs. 10-13."""

import math

import numpy as np

from hydraulic_axis.compare.features import BAR

OTHER_COLORS = ('tab:purple', 'tab:olive', 'tab:cyan', 'tab:brown')


def warm_up():
    """Draw a small figure with the report's kinds of artists and encode it as PNG, in memory.

    The first figure of a process pays for finding and loading the fonts, the glyph caches and
    the PNG encoder (about a third of :func:`plot_report`'s 0.5-0.8 s); ``hydraulic-axis run``
    calls this while its nodes run.
    """
    import io

    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0.0, 1.0], [0.0, 1.0], lw=1.4, label='0123456789 abc')
    ax.axvline(0.5, color='0.6', ls=':', lw=1)
    ax.errorbar([0.5], [0.5], yerr=[0.1], xerr=[0.1], fmt='s', ms=5, capsize=4)
    ax.axhspan(0.2, 0.3, alpha=0.12, lw=0)
    ax.set_xlabel('t [s]')
    ax.set_ylabel('p [bar]')
    ax.set_title('p_A')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    fig.suptitle('warm-up', fontsize=10)
    fig.savefig(io.BytesIO(), format='png', dpi=110)
    plt.close(fig)


#: gid of the marks of a curve leaving the panel (marker and value at the edge)
CLIPPED_GID = 'clipped'
#: longest path shown in the title (its end kept)
TITLE_PATH_CHARS = 48


def plot_report(report, path, dpi=110):
    """Write :func:`report_figure` to ``path`` (PNG)."""
    import matplotlib.pyplot as plt

    fig = report_figure(report)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def report_figure(report):
    """Draw the whole experiment (0-3 s) and the opening detail (0.9-1.2 s) for p_A and p_B.

    Traces are on the paper's time line (valve opening at 1 s). A measured trace is drawn as a
    line; measured features without a trace as markers with error bars (the tolerance): the
    peak at the simulated peak time (the paper gives no time), the motion and end pressures
    across their windows. The y range is the report's own simulation and the measurement's; a
    further simulation going beyond it is marked at the panel's edge (a triangle at its extreme
    and the value in bar, gid :data:`CLIPPED_GID`). The title keeps within the figure (long
    paths shortened to their end).
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    sim_ev = report.sim_features.events
    duration = float(report.conditions.get('duration_s', 3.0))
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    fig.subplots_adjust(left=0.06, right=0.985, bottom=0.065, top=0.9, wspace=0.16, hspace=0.3)
    for col, (name, label) in enumerate((('p_a', 'p_A'), ('p_b', 'p_B'))):
        for row, (xlim, title) in enumerate((((0.0, duration), f'{label}, whole experiment'),
                                             ((0.9, 1.2), f'{label}, valve opening detail '
                                              f'(Fig. {12 + col})'))):
            ax = axes[row][col]
            ts = sim_ev.to_paper_time(report.sim_trace.t)
            ax.plot(ts, report.sim_trace[name] / BAR, color='tab:blue', lw=1.4,
                    label=getattr(report, 'preset', '') or 'simulation')
            for other, color in zip(getattr(report, 'columns', [])[1:], OTHER_COLORS):
                ev = other.sim_features.events
                ax.plot(ev.to_paper_time(other.sim_trace.t), other.sim_trace[name] / BAR,
                        color=color, lw=1.0, label=other.preset or other.simulation)
            if report.meas_trace is not None:
                mev = report.meas_features.events
                ax.plot(mev.to_paper_time(report.meas_trace.t), report.meas_trace[name] / BAR,
                        color='tab:red', lw=1.1, label='measurement')
            else:
                _feature_markers(ax, report, name, row == 1)
            for edge in (sim_ev.valve_open_s, sim_ev.valve_open_s + sim_ev.t_close
                         - sim_ev.t_open):
                ax.axvline(edge, color='0.6', ls=':', lw=1)
            if math.isfinite(sim_ev.t_end) and row == 0:
                ax.axvline(float(sim_ev.to_paper_time(sim_ev.t_end)), color='tab:green',
                           ls='--', lw=0.8, label='end stop (sim.)')
            ax.set_xlim(*xlim)
            _ylim(ax, ts, report.sim_trace[name] / BAR, xlim, report, name)
            _mark_clipped(ax, xlim)
            ax.set_xlabel('t [s] (valve opening at 1 s)')
            ax.set_ylabel(f'{label} [bar]')
            ax.set_title(title)
            ax.grid(True, alpha=0.3)
            ax.legend(loc='best', fontsize=8)
    damaged = getattr(report, 'damage', None) or getattr(
        getattr(report, 'primary', None), 'damage', None)
    verdict = ('NO VERDICT (damaged input)' if damaged else
               'PASS' if report.passed else 'FAIL')
    title = fig.suptitle(f'{_short(report.simulation)} vs. {_short(report.measurement)}\n'
                         f'{verdict} (simulations through the transducer + logger model)',
                         fontsize=10)
    _fit_text(fig, title)
    return fig


def _short(text, limit=TITLE_PATH_CHARS):
    """``text`` with every word longer than ``limit`` (a path) cut to its last characters."""
    words = str(text).split(' ')
    return ' '.join(w if len(w) <= limit else '…' + w[-(limit - 1):] for w in words)


def _fit_text(fig, text, margin=4):
    """Shrink ``text`` until it fits in the figure's width (``margin`` pixels each side)."""
    renderer = fig.canvas.get_renderer()
    width = fig.bbox.width
    while text.get_fontsize() > 6:
        box = text.get_window_extent(renderer)
        if box.x0 >= margin and box.x1 <= width - margin:
            return
        text.set_fontsize(text.get_fontsize() - 0.5)


def _mark_clipped(ax, xlim):
    """A curve that leaves the panel above or below: a triangle at the edge where its extreme
    is, and the value (bar), both in the curve's colour (gid :data:`CLIPPED_GID`)."""
    low, high = ax.get_ylim()
    marked = False
    for line in list(ax.get_lines()):
        x = np.asarray(line.get_xdata(), dtype=float)
        y = np.asarray(line.get_ydata(), dtype=float)
        if x.size < 3 or line.get_label().startswith('_'):
            continue
        inside = (x >= xlim[0]) & (x <= xlim[1]) & np.isfinite(y)
        if not np.any(inside):
            continue
        xs, ys = x[inside], y[inside]
        for k, edge, beyond, va, marker in (
                (int(np.argmax(ys)), high, ys.max() > high, 'top', '^'),
                (int(np.argmin(ys)), low, ys.min() < low, 'bottom', 'v')):
            if not beyond:
                continue
            frac = 0.985 if va == 'top' else 0.015
            ax.plot([xs[k]], [frac], marker=marker, color=line.get_color(), ms=8,
                    transform=ax.get_xaxis_transform(), clip_on=False, ls='none',
                    gid=CLIPPED_GID,
                    label=None if marked else 'off scale: extreme value [bar]')
            marked = True
            right = (xs[k] - xlim[0]) > 0.75 * (xlim[1] - xlim[0])
            ax.annotate(f'{ys[k]:.1f}', (xs[k], frac), xycoords=ax.get_xaxis_transform(),
                        xytext=(-7 if right else 7, -3 if va == 'top' else 3),
                        textcoords='offset points', ha='right' if right else 'left', va=va,
                        fontsize=8, color=line.get_color(), gid=CLIPPED_GID,
                        bbox=dict(boxstyle='round,pad=0.15', fc='white', ec='none',
                                  alpha=0.8))


def _markers(report, name):
    """(x, xerr, value, tolerance) of the measured features of ``name`` on the paper time line."""
    ev = report.sim_features.events
    result = []
    for kind in ('peak', 'motion', 'end'):
        f = report.features.get(f'{name}_{kind}_bar')
        if f is None or not f.checked:
            continue
        if kind == 'peak':
            t_sim = report.sim_features.peak_times.get(name, math.nan)
            if not math.isfinite(t_sim):
                continue
            x, xerr = float(ev.to_paper_time(t_sim)), 0.0
        else:
            a, b = ev.window(kind)
            if not math.isfinite(a):
                continue
            a, b = float(ev.to_paper_time(a)), float(ev.to_paper_time(b))
            x, xerr = 0.5 * (a + b), 0.5 * (b - a)
        result.append((x, xerr, f.measured, f.tolerance))
    return result


def _feature_markers(ax, report, name, detail):
    motion = report.features.get(f'{name}_motion_bar')
    if detail and motion is not None and motion.checked:
        ax.axhspan(motion.measured - motion.tolerance, motion.measured + motion.tolerance,
                   color='tab:red', alpha=0.12, lw=0, label='measured motion level ± tolerance')
    for i, (x, xerr, value, tol) in enumerate(_markers(report, name)):
        ax.errorbar([x], [value], yerr=[tol], xerr=[xerr] if xerr else None, fmt='s',
                    color='tab:red', ms=5, capsize=4, lw=1.2,
                    label='measured feature ± tolerance' if i == 0 else None)


def _ylim(ax, ts, ys, xlim, report, name):
    m = (ts >= xlim[0]) & (ts <= xlim[1])
    values = [ys[m]] if np.any(m) else [ys]
    if report.meas_trace is not None:
        tm = report.meas_features.events.to_paper_time(report.meas_trace.t)
        mm = (tm >= xlim[0]) & (tm <= xlim[1])
        if np.any(mm):
            values.append(report.meas_trace[name][mm] / BAR)
    else:
        for x, xerr, value, tol in _markers(report, name):
            if x + xerr >= xlim[0] and x - xerr <= xlim[1]:
                values.append(np.array([value + tol, value - tol]))
    high = max(float(np.max(v)) for v in values if v.size)
    low = min(float(np.min(v)) for v in values if v.size)
    span = max(high - min(low, 0.0), 1.0)
    ax.set_ylim(min(low, 0.0) - 0.03 * span, high + 0.08 * span)
