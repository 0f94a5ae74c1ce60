# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Parameter studies of the experiment's features on Dask: designs, runs, tables, sensitivity.

The library of ``hydraulic-axis sweep`` (:mod:`hydraulic_axis.commands.sweep`, which parses the
arguments and writes the outputs). Designs (:func:`design`, ``method``):

``grid``
    full factorial, ``levels`` values per parameter between its bounds;
``lhs``
    ``samples`` points of a Latin hypercube between the bounds (``scipy.stats.qmc``);
``mc``
    Monte Carlo: ``samples`` normal draws around each parameter's start value with its stated
    uncertainty (1 sigma), clipped to the bounds;
``oat``
    one at a time: the start point, then each parameter alone over ``levels`` values between
    its bounds, the others at their start values;
``sobol``
    variance-based: Saltelli's sampling (a scrambled Sobol' sequence of dimension 2d split into
    matrices A and B, plus the d matrices AB_i = A with column i from B; ``samples`` base
    points, a power of 2, so N (d + 2) runs), first-order indices by Saltelli et al. (2010,
    Table 2 (b)) and total indices by Jansen (1999), with 95 % bootstrap intervals.

Every run is one simulation of the experiment and its features
(:mod:`hydraulic_axis.compare.features`). Influence measure per method (:func:`sensitivity`):
sobol - total index S_T (first-order S_1 beside it); lhs, mc, grid - |Spearman rank
correlation| of feature and parameter; oat - the feature's range over that parameter's sweep
[feature unit]. Figures: :func:`sensitivity_figure` (ranking), :func:`scatter_figure`
(features against parameters).
"""

import math

import numpy as np

from hydraulic_axis.errors import UserError

SWEEP_METHODS = ('grid', 'lhs', 'mc', 'oat', 'sobol')
OUTPUTS = ('table.csv', 'table.parquet', 'sensitivity.csv', 'sensitivity.json',
           'sensitivity.png', 'scatter.png')
BOOTSTRAP = 1000
#: an index whose 95 % interval is narrower than this is resolved even if it is smaller
RESOLVE_FLOOR = 0.01
CONSTANT_REL = 1e-6    # a feature spreading less than this (relative) is constant


def design(method, parameters, samples=None, levels=5, seed=1):
    """(points [runs x d] in physical units, block label per run)."""
    from scipy.stats import qmc
    d = len(parameters)
    lo = np.array([p.lower for p in parameters])
    hi = np.array([p.upper for p in parameters])
    start = np.array([p.start for p in parameters])
    if method in ('grid', 'oat') and (levels is None or levels < 2):
        raise UserError(f'--levels: expected >= 2, got {levels}')
    if method == 'grid':
        axes = [np.linspace(a, b, levels) for a, b in zip(lo, hi)]
        mesh = np.meshgrid(*axes, indexing='ij')
        pts = np.column_stack([m.ravel() for m in mesh])
        return pts, ['grid'] * len(pts)
    if method == 'oat':
        pts, blocks = [start.copy()], ['nominal']
        for i, p in enumerate(parameters):
            for v in np.linspace(p.lower, p.upper, levels):
                q = start.copy()
                q[i] = v
                pts.append(q)
                blocks.append(f'oat:{p.name}')
        return np.array(pts), blocks
    n = 256 if samples is None else int(samples)
    if n < 2:
        raise UserError(f'--samples: expected >= 2, got {n}')
    if method == 'lhs':
        u = qmc.LatinHypercube(d=d, seed=seed).random(n)
        return lo + u * (hi - lo), ['lhs'] * n
    if method == 'mc':
        sd = np.array([p.uncertainty for p in parameters])
        missing = [p.name for p in parameters if not math.isfinite(p.uncertainty)]
        if missing:
            raise UserError(f'--method mc: no --uncertainty NAME=SD for {", ".join(missing)}')
        rng = np.random.default_rng(seed)
        pts = np.clip(start + sd * rng.standard_normal((n, d)), lo, hi)
        return pts, ['mc'] * n
    if method == 'sobol':
        if n & (n - 1):
            raise UserError(f'--samples: sobol needs a power of 2 base points, got {n}')
        u = qmc.Sobol(d=2 * d, scramble=True, seed=seed).random(n)
        a, b = u[:, :d], u[:, d:]
        mats, blocks = [a, b], ['A'] * n + ['B'] * n
        for i, p in enumerate(parameters):
            ab = a.copy()
            ab[:, i] = b[:, i]
            mats.append(ab)
            blocks += [f'AB:{p.name}'] * n
        pts = np.vstack(mats)
        return lo + pts * (hi - lo), blocks
    raise UserError(f'--method: unknown {method!r}')


def run_point(item, exp):
    """One sweep run in a worker: (features dict, ok, error)."""
    from hydraulic_axis.fit.objective import model_features, simulate_experiment
    names, values = item
    try:
        trace = simulate_experiment(exp, dict(zip(names, map(float, values))))
        feats = model_features(exp, trace).values
        return dict(feats), True, ''
    except (UserError, ValueError) as exc:
        return {}, False, str(exc).splitlines()[0]


def run_design(engine, exp, names, points, chunk=8, label='sweep'):
    """Run every point on the engine; MapResult of (features, ok, error) or None."""
    shared = engine.scatter(exp)
    items = [(tuple(names), tuple(map(float, p))) for p in points]
    return engine.map(run_point, items, shared=shared, chunk=chunk, label=label)


def table_columns(names, features, points, blocks, results, reason='interrupted'):
    """Column dict of the table (numpy arrays / lists), one row per run in run order."""
    cols = {'run': np.arange(len(points)), 'block': list(blocks)}
    for i, name in enumerate(names):
        cols[name] = points[:, i].astype(float)
    for f in features:
        cols[f] = np.array([r[0].get(f, math.nan) if r is not None else math.nan
                            for r in results], dtype=float)
    cols['ok'] = [bool(r[1]) if r is not None else False for r in results]
    cols['error'] = [r[2] if r is not None else f'not run ({reason})' for r in results]
    return cols


def write_tables(cols, out):
    """Write table.csv, and table.parquet where pyarrow can be imported.

    Returns None, or the one line saying why table.parquet was not written: pyarrow is missing,
    or refuses the numpy at hand (pyarrow >= 26 needs numpy 2; Ubuntu 24.04 has numpy 1.26).
    """
    import csv

    keys = list(cols)
    with open(out / 'table.csv', 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(keys)
        for i in range(len(cols['run'])):
            row = []
            for k in keys:
                v = cols[k][i]
                if isinstance(v, (float, np.floating)):
                    row.append('' if not math.isfinite(v) else repr(float(v)))
                else:
                    row.append(v.item() if isinstance(v, np.generic) else v)
            w.writerow(row)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return f'table.parquet not written: pyarrow cannot be imported ({reason}); ' \
               'table.csv holds the same rows'
    arrays = {}
    for k in keys:
        v = cols[k]
        if isinstance(v, np.ndarray) and v.dtype.kind == 'f':
            arrays[k] = pa.array(v, mask=~np.isfinite(v))  # absent feature: null
        else:
            arrays[k] = pa.array(v.tolist() if isinstance(v, np.ndarray) else v)
    pq.write_table(pa.table(arrays), out / 'table.parquet')
    return None


def _spearman(x, y):
    from scipy.stats import spearmanr
    m = np.isfinite(x) & np.isfinite(y)
    if m.sum() < 3 or np.ptp(y[m]) == 0 or np.ptp(x[m]) == 0:
        return 0.0
    return float(spearmanr(x[m], y[m]).statistic)


def sobol_indices(fa, fb, fab, rng=None, bootstrap=BOOTSTRAP):
    """First-order (Saltelli 2010) and total (Jansen 1999) indices of one output.

    ``fa``, ``fb``: outputs on A and B (N,), ``fab``: (d, N) outputs on AB_i. Returns dict of
    arrays S1, ST, their 95 % percentile-bootstrap intervals (S1_low, S1_high, ST_low,
    ST_high; ``bootstrap`` resamples of the N base rows) and the intervals' half-widths
    S1_conf, ST_conf. Runs with a NaN output are dropped from all matrices (the same base
    rows). The outputs are centred on their mean first (the estimators' expectations do not
    change, their variance does).
    """
    fa, fb, fab = np.asarray(fa), np.asarray(fb), np.asarray(fab)
    keep = np.isfinite(fa) & np.isfinite(fb) & np.all(np.isfinite(fab), axis=0)
    fa, fb, fab = fa[keep], fb[keep], fab[:, keep]
    d, n = fab.shape
    if n:  # centred: same expectation, far less variance when the mean is large (t_end ~ 2 s)
        centre = np.mean(np.concatenate([fa, fb]))
        fa, fb, fab = fa - centre, fb - centre, fab - centre

    def est(idx):
        a, b, ab = fa[idx], fb[idx], fab[:, idx]
        var = np.var(np.concatenate([a, b]))
        if not var > 0:
            return np.zeros(d), np.zeros(d)
        s1 = np.mean(b * (ab - a), axis=1) / var
        st = 0.5 * np.mean((a - ab) ** 2, axis=1) / var
        return s1, st
    if n < 2:
        nan = np.full(d, math.nan)
        return {'S1': nan, 'ST': nan, 'S1_conf': nan, 'ST_conf': nan, 'S1_low': nan,
                'S1_high': nan, 'ST_low': nan, 'ST_high': nan, 'n': n}
    s1, st = est(np.arange(n))
    rng = rng or np.random.default_rng(0)
    boots = [est(rng.integers(0, n, n)) for _ in range(bootstrap)]
    b1 = np.array([b[0] for b in boots])
    bt = np.array([b[1] for b in boots])
    lo1, hi1 = np.percentile(b1, [2.5, 97.5], axis=0)
    lot, hit = np.percentile(bt, [2.5, 97.5], axis=0)
    return {'S1': s1, 'ST': st, 'S1_low': lo1, 'S1_high': hi1, 'ST_low': lot, 'ST_high': hit,
            'S1_conf': 0.5 * (hi1 - lo1), 'ST_conf': 0.5 * (hit - lot), 'n': n}


def resolution(value, low, high, n):
    """(resolved, base points that would resolve it) of one index and its 95 % interval.

    Resolved: the interval is no wider than the index (or than :data:`RESOLVE_FLOOR` for an
    index below it, which is then known to be small). Otherwise the width shrinks as
    1/sqrt(N): N (width / target)^2 base points, rounded up to a power of 2, would resolve it.
    """
    width = float(high - low)
    target = max(abs(float(value)), RESOLVE_FLOOR)
    if not math.isfinite(width) or width <= target:
        return True, None
    need = n * (width / target) ** 2
    return False, int(2 ** math.ceil(math.log2(max(need, 2))))


def is_constant(y):
    """True when the finite values of ``y`` spread by less than :data:`CONSTANT_REL` of their
    magnitude: the feature does not change over the box (what is left is the solver's
    rounding, whose variance would make any index a ratio of noise).
    """
    y = np.asarray(y, dtype=float)
    y = y[np.isfinite(y)]
    if y.size == 0:
        return False
    return bool(np.ptp(y) <= CONSTANT_REL * max(float(np.max(np.abs(y))), 1e-300))


def sensitivity(method, names, features, cols, blocks, seed=1):
    """Per feature: [{parameter, measure, value, rank, ...}] sorted by influence.

    A feature that is constant over the box (:func:`is_constant`) gets value 0 for every
    parameter and ``constant: True`` in each row.
    """
    blocks = np.array(blocks)
    out = {}
    for f in features:
        y = cols[f]
        rows = []
        if not np.isfinite(y).any():
            out[f] = []
            continue
        if is_constant(y):
            measure = {'sobol': 'S_T', 'oat': 'range'}.get(method, '|spearman|')
            extra = {'conf95': 0.0, 'conf95_low': 0.0, 'conf95_high': 0.0, 'S1': 0.0,
                     'S1_conf95': 0.0, 'S1_low': 0.0, 'S1_high': 0.0, 'resolved': True,
                     'base_points_to_resolve': None} if method == 'sobol' else {}
            out[f] = [dict({'parameter': n, 'measure': measure, 'value': 0.0, 'constant': True,
                            'rank': rank}, **extra) for rank, n in enumerate(names, 1)]
            continue
        if method == 'sobol':
            fa, fb = y[blocks == 'A'], y[blocks == 'B']
            fab = np.array([y[blocks == f'AB:{n}'] for n in names])
            idx = sobol_indices(fa, fb, fab, np.random.default_rng(seed))
            for i, n in enumerate(names):
                ok_t, need_t = resolution(idx['ST'][i], idx['ST_low'][i], idx['ST_high'][i],
                                          idx['n'])
                ok_1, need_1 = resolution(idx['S1'][i], idx['S1_low'][i], idx['S1_high'][i],
                                          idx['n'])
                needs = [v for v in (need_t, need_1) if v is not None]
                rows.append({'parameter': n, 'measure': 'S_T', 'value': float(idx['ST'][i]),
                             'conf95': float(idx['ST_conf'][i]),
                             'conf95_low': float(idx['ST_low'][i]),
                             'conf95_high': float(idx['ST_high'][i]), 'S1': float(idx['S1'][i]),
                             'S1_conf95': float(idx['S1_conf'][i]),
                             'S1_low': float(idx['S1_low'][i]),
                             'S1_high': float(idx['S1_high'][i]), 'runs_used': idx['n'],
                             'resolved': bool(ok_t and ok_1), 'ST_resolved': ok_t,
                             'S1_resolved': ok_1,
                             'S1_includes_zero': bool(idx['S1_low'][i] <= 0 <= idx['S1_high'][i]),
                             'base_points_to_resolve': max(needs) if needs else None})
        elif method == 'oat':
            for n in names:
                sel = y[blocks == f'oat:{n}']
                sel = sel[np.isfinite(sel)]
                rows.append({'parameter': n, 'measure': 'range',
                             'value': float(np.ptp(sel)) if sel.size else math.nan})
        else:
            for n in names:
                rho = _spearman(cols[n], y)
                rows.append({'parameter': n, 'measure': '|spearman|', 'value': abs(rho),
                             'spearman': rho})
        rows.sort(key=lambda r: -r['value'] if math.isfinite(r['value']) else math.inf)
        for rank, r in enumerate(rows, 1):
            r['rank'] = rank
        out[f] = rows
    return out


def unresolved_indices(sens):
    """The Sobol' indices whose 95 % interval is wider than the index (see resolution)."""
    out = []
    for feat, rows in sens.items():
        for r in rows:
            for key, low, high, flag in (('value', 'conf95_low', 'conf95_high', 'ST_resolved'),
                                         ('S1', 'S1_low', 'S1_high', 'S1_resolved')):
                if r.get(flag, True) is False:
                    ok, need = resolution(r[key], r[low], r[high], r['runs_used'])
                    out.append({'feature': feat, 'parameter': r['parameter'],
                                'runs_used': r['runs_used'],
                                'includes_zero': bool(r[low] <= 0 <= r[high]),
                                'index': 'S_T' if key == 'value' else 'S_1',
                                'value': r[key], 'low': r[low], 'high': r[high],
                                'base_points_to_resolve': need})
    return out


def write_sensitivity_csv(sens, path):
    """sensitivity.csv: one row per feature and parameter; for sobol with both indices, their
    95 % bootstrap intervals, whether they are resolved and the base points that would."""
    keys = ('conf95_low', 'conf95_high', 'S1', 'S1_low', 'S1_high', 'resolved',
            'base_points_to_resolve')
    sobol = any(r.get('measure') == 'S_T' for rows in sens.values() for r in rows)
    with open(path, 'w', encoding='utf-8') as f:
        f.write('feature,rank,parameter,measure,value'
                + (',' + ','.join(keys) if sobol else '') + '\n')
        for feat, rows in sens.items():
            for r in rows:
                extra = ''
                if sobol:
                    extra = ''.join(',' + ('' if r.get(k) is None else
                                           str(r[k]).lower() if isinstance(r[k], bool) else
                                           repr(r[k])) for k in keys)
                f.write(f'{feat},{r["rank"]},{r["parameter"]},{r["measure"]},'
                        f'{r["value"]!r}{extra}\n')


def plot_sensitivity(sens, names, path, method):
    """Write :func:`sensitivity_figure` to ``path`` (PNG)."""
    import matplotlib.pyplot as plt
    fig = sensitivity_figure(sens, names, method)
    if fig is None:
        return
    fig.savefig(path, dpi=100)
    plt.close(fig)


def sensitivity_figure(sens, names, method):
    """The ranking per feature (None when no feature has one)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    feats = [f for f in sens if sens[f]]
    if not feats:
        return None
    ncol = 2
    nrow = int(math.ceil(len(feats) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(12, 2.2 + 1.0 * nrow * max(1, len(names))
                                                  * 0.45), squeeze=False,
                             constrained_layout=True)
    for ax, f in zip(axes.flat, feats):
        rows = sens[f][::-1]
        labels = [r['parameter'] for r in rows]
        vals = [r['value'] for r in rows]
        if method == 'sobol':
            def bars(key, lo, hi):
                v = np.array([r[key] for r in rows])
                return v, np.vstack([np.maximum(v - [r[lo] for r in rows], 0.0),
                                     np.maximum(np.array([r[hi] for r in rows]) - v, 0.0)])
            vt, et = bars('value', 'conf95_low', 'conf95_high')
            v1, e1 = bars('S1', 'S1_low', 'S1_high')
            ok = [r.get('resolved', True) for r in rows]
            colours = ['tab:blue' if o else 'lightsteelblue' for o in ok]
            ax.barh(labels, vt, xerr=et, color=colours, label='S_T (95 % bootstrap)',
                    capsize=2)
            ax.barh(labels, v1, xerr=e1, height=0.4, color='tab:orange', label='S_1',
                    capsize=2, error_kw={'ecolor': 'saddlebrown'})
            for y, o in enumerate(ok):
                if not o:
                    ax.annotate('unresolved', (0, y), xytext=(2, 4), textcoords='offset points',
                                fontsize=7, color='tab:red')
            ax.legend(fontsize=7, loc='lower right')
        else:
            ax.barh(labels, vals, color='tab:blue', label=rows[0]['measure'] if rows else '')
        ax.set_title(f + (' (constant over the box)' if rows and rows[0].get('constant')
                          else ''), fontsize=9)
        if rows and rows[0].get('constant'):
            ax.set_xlim(0.0, 1.0)
        ax.tick_params(labelsize=8)
        ax.grid(True, axis='x', alpha=0.3)
    for ax in list(axes.flat)[len(feats):]:
        ax.axis('off')
    measure = {'sobol': 'S_T, S_1 inside, 95 % bootstrap; pale: interval wider than the '
                        'index',
               'oat': 'feature range over the one-at-a-time sweep [feature unit]'}.get(
        method, '|Spearman rank correlation|')
    fig.suptitle(f'Parameters ranked by influence per feature ({method}: {measure})')
    return fig


def plot_scatter(cols, names, features, path, dpi=150):
    """Write :func:`scatter_figure` to ``path`` (PNG, ``dpi``)."""
    import matplotlib.pyplot as plt
    fig = scatter_figure(cols, names, features)
    if fig is None:
        return
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def _decade(values):
    """Power of 1000 that brings the largest finite |value| into [0.01, 1000) (0: none)."""
    v = np.asarray(values, dtype=float)
    v = np.abs(v[np.isfinite(v)])
    top = float(v.max()) if v.size else 0.0
    if not top > 0:
        return 0
    return int(3 * math.floor(math.log10(top) / 3)) if not 0.01 <= top < 1000 else 0


def _axis_label(name, unit, exponent):
    scale = f'1e{exponent} ' if exponent else ''
    inside = f'{scale}{unit}'.strip() or '-'
    return f'{name} [{inside}]'


def scatter_figure(cols, names, features):
    """Every feature that varies over the box against every parameter, one panel each.

    Features constant over the box (:func:`is_constant`: only the solver's rounding is left)
    are left out and named in the title; values are scaled by a power of 1000 named in the
    axis label with the unit (no offset text to collide with the panel above). None when no
    feature has a finite value.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from hydraulic_axis.compare.features import FEATURES
    from hydraulic_axis.model.params import SPECS_BY_NAME
    finite = [f for f in features if np.isfinite(cols[f]).any()]
    feats = [f for f in finite if not is_constant(cols[f])]
    constant = [f for f in finite if f not in feats]
    if not feats:
        return None
    fig, axes = plt.subplots(len(feats), len(names), squeeze=False,
                             figsize=(3.4 * len(names) + 0.6, 2.5 * len(feats) + 0.9),
                             constrained_layout=True)
    for j, n in enumerate(names):
        spec = SPECS_BY_NAME.get(n)
        ex = _decade(cols[n])
        x = np.asarray(cols[n], dtype=float) / 10.0 ** ex
        for i, f in enumerate(feats):
            ey = _decade(cols[f])
            ax = axes[i, j]
            ax.plot(x, np.asarray(cols[f], dtype=float) / 10.0 ** ey, '.', ms=3, alpha=0.6)
            ax.ticklabel_format(useOffset=False, style='plain')
            ax.tick_params(labelsize=8)
            ax.grid(True, alpha=0.3)
            ax.set_xlabel(_axis_label(n, spec.unit if spec else '', ex), fontsize=9)
            if j == 0:
                ax.set_ylabel(_axis_label(f, FEATURES.get(f, ''), ey), fontsize=9)
    title = f'Features against parameters ({len(np.asarray(cols[names[0]]))} runs)'
    if constant:
        import textwrap
        width = max(40, int(fig.get_figwidth() * 13))
        note = 'constant over the box, not shown: ' + ', '.join(constant)
        title += '\n' + textwrap.fill(note, width)
    fig.suptitle(title, fontsize=10)
    return fig
