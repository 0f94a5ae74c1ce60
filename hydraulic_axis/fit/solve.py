# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The optimisers: bounded least squares (trf), multi-start, differential evolution.

All work in the unit cube ``z`` (each parameter scaled between its bounds). Simulations run on
the :class:`~hydraulic_axis.fit.engine.Engine`:

- ``trf`` (default): ``scipy.optimize.least_squares(method='trf')`` from the start values; the
  finite-difference Jacobian (one-sided, step ``fd_step`` of the bound span, inward at a
  bound) is computed as n parallel Dask tasks;
- ``multistart``: ``starts`` local trf fits from the start values and a Latin hypercube of
  further starts (``scipy.stats.qmc``), one Dask task each; the best is kept;
- ``global``: ``scipy.optimize.differential_evolution`` with its population evaluated as Dask
  tasks (``workers=``), polished by trf.

After the search, the cost is **probed at the interval's scale**: at the optimum plus and minus
two standard errors of each parameter (2n simulations), the cost actually found is compared
with the rise the linearisation predicts (0.5 |J dz|^2, the same J that gives the intervals).
A probe below the optimum's cost means the search did not end at a minimum; a rise outside
a factor :data:`PROBE_RATIO` of the prediction means the cost is not quadratic there (a
non-smooth objective, e.g. stick-slip, whose narrow valleys are not what a finite-difference
Jacobian over 1 % of the bounds sees): either way the intervals are not valid and the fit is
reported as not converged.

Interruption (Ctrl-C) stops the search; the best point evaluated so far is returned with
``interrupted = True``.
"""

import dataclasses
import math

import numpy as np

from hydraulic_axis.fit.objective import unit_cost, unit_residuals

METHODS = ('trf', 'multistart', 'global')
#: probes of the interval: the actual cost rise must be within this factor of the predicted
PROBE_RATIO = 3.0
#: probes at this many standard errors
PROBE_SE = 2.0
#: coarse stages of a trace fit: residuals averaged over these windows [s] (see fit)
SMOOTH_WINDOWS_S = (0.05,)
#: (xtol, ftol, gtol) of trf in the coarse stages
COARSE_TOL = (1e-4, 1e-5, 1e-5)


class FitInterrupted(Exception):
    pass


@dataclasses.dataclass
class FitResult:
    z: np.ndarray
    x: np.ndarray
    residuals: np.ndarray
    jac_unit: np.ndarray
    cost: float
    converged: bool
    message: str
    nfev: int
    method: str
    starts: list
    interrupted: bool = False
    failed_runs: int = 0
    #: the profiled lags at the optimum (experiments with ``align: offset``): dicts with
    #: name, lag_s, curvature (sum (dr/dL)^2), reference_time_s and lag_gradient_unit
    #: (dL/dz by the Jacobian's finite differences)
    offsets: list = dataclasses.field(default_factory=list)
    #: the interval probes (see the module docstring): dicts with parameter, side, dz,
    #: predicted and actual cost rise; ``probes_ok`` False when one fails
    probes: list = dataclasses.field(default_factory=list)
    probes_ok: bool = True
    probe_message: str = ''
    stages: list = dataclasses.field(default_factory=list)
    #: the command's exit status when it stopped early (130 interrupted, 3 no worker left)
    stop_status: int = None


class Evaluator:
    """Residuals at points of the unit cube, on the engine (or in this process without one)."""

    def __init__(self, problem, engine=None, label='fit'):
        self.problem = problem
        self.engine = engine
        self.shared = engine.scatter(problem) if engine is not None else problem
        self.nfev = 0
        self.failed = 0
        self.best = None
        self._cache = {}
        self._offsets = {}
        self.bar = engine.progress_bar(label) if engine is not None else None

    def _note(self, z, res):
        self.nfev += 1
        self.failed += res['failed']
        cost = 0.5 * float(res['r'] @ res['r'])
        if self.best is None or cost < self.best[1]:
            self.best = (np.array(z), cost, res['r'])
            if self.bar is not None:
                self.bar.status = f'best cost {cost:.4g}'

    def many(self, zs):
        zs = [np.asarray(z, dtype=float) for z in zs]
        if self.engine is None:
            out = [unit_residuals(z, self.problem) for z in zs]
        else:
            out = self.engine.map(unit_residuals, zs, shared=self.shared, chunk=1, bar=self.bar)
            if out.interrupted:
                for z, res in zip(zs, out):
                    if res is not None:
                        self._note(z, res)
                raise FitInterrupted()
        for z, res in zip(zs, out):
            self._note(z, res)
            self._cache[z.tobytes()] = res['r']
            self._offsets[z.tobytes()] = res.get('offsets') or []
        return [res['r'] for res in out]

    def offsets_at(self, z, step):
        """The profiled lags at ``z`` with their gradient dL/dz over the Jacobian's points
        (call after :meth:`jacobian` at the same ``z`` and ``step``)."""
        z = np.asarray(z, dtype=float)
        base = self._offsets.get(z.tobytes()) or []
        h = np.where(z + step <= 1.0, step, -step)
        out = []
        for k, entry in enumerate(base):
            if entry is None:
                continue
            grad = []
            for i in range(z.size):
                p = z.copy()
                p[i] += h[i]
                other = (self._offsets.get(p.tobytes()) or [None] * (k + 1))[k]
                grad.append((other['lag_s'] - entry['lag_s']) / h[i] if other else math.nan)
            out.append(dict(entry, lag_gradient_unit=grad))
        return out

    def residuals(self, z):
        z = np.asarray(z, dtype=float)
        key = z.tobytes()
        if key not in self._cache:
            self.many([z])
        return self._cache[key]

    def jacobian(self, z, step):
        """Forward differences in the unit cube, the n columns evaluated in parallel."""
        z = np.asarray(z, dtype=float)
        r0 = self.residuals(z)
        h = np.where(z + step <= 1.0, step, -step)
        points = []
        for i in range(z.size):
            p = z.copy()
            p[i] += h[i]
            points.append(p)
        cols = self.many(points)
        return np.column_stack([(c - r0) / hi for c, hi in zip(cols, h)])


def _least_squares(ev, z0, step, max_nfev, coarse=False):
    """trf in the unit cube; ``coarse``: a stage's looser tolerances (the next refines)."""
    from scipy.optimize import least_squares
    tol = COARSE_TOL if coarse else (1e-6, 1e-8, 1e-8)
    return least_squares(ev.residuals, np.clip(z0, 0.0, 1.0),
                         jac=lambda z: ev.jacobian(z, step), bounds=(0.0, 1.0),
                         method='trf', x_scale=1.0, xtol=tol[0], ftol=tol[1], gtol=tol[2],
                         max_nfev=max_nfev)


def local_fit_task(item, problem):
    """One local fit in a worker (serial simulations): the multi-start task."""
    z0, step, max_nfev, coarse = item
    ev = Evaluator(problem)
    sol = _least_squares(ev, np.asarray(z0), step, max_nfev, coarse)
    return {'z0': list(map(float, z0)), 'z': sol.x.tolist(), 'cost': float(sol.cost),
            'status': int(sol.status), 'message': str(sol.message), 'nfev': ev.nfev}


class _DaskMapper:
    """``workers=`` callable for differential_evolution: the population as Dask tasks."""

    def __init__(self, ev):
        self.ev = ev

    def __call__(self, func, iterable):
        zs = [np.asarray(z, dtype=float) for z in iterable]
        chunk = max(1, len(zs) // (4 * max(1, self.ev.engine.n_workers)))
        out = self.ev.engine.map(unit_cost, zs, shared=self.ev.shared, chunk=chunk,
                                 bar=self.ev.bar)
        if out.interrupted:
            raise FitInterrupted()
        self.ev.nfev += len(zs)
        return list(out)


def smoothing_blocks(problem, smooth):
    """Block lengths [samples] of the coarse stages for the trace experiments (``smooth``:
    window lengths [s]); [] when no experiment fits a trace."""
    traced = [exp for exp in problem.experiments if exp.uses_trace]
    if not traced or not smooth:
        return []
    blocks = []
    for window in smooth:
        per_exp = {}
        for exp in traced:
            step = float(np.median(np.diff(exp.trace_times))) if exp.trace_times.size > 1 else 0
            per_exp[exp.name] = max(1, int(round(window / step))) if step > 0 else 1
        if any(b > 1 for b in per_exp.values()):
            blocks.append((float(window), per_exp))
    return blocks


def _with_blocks(problem, per_exp, start=None):
    """A copy of ``problem`` whose trace residuals are block means (``per_exp``: name ->
    block length) and, optionally, other start values."""
    from hydraulic_axis.fit.problem import Problem
    exps = [dataclasses.replace(exp, smooth_block=per_exp.get(exp.name, 1))
            for exp in problem.experiments]
    params = problem.parameters
    if start is not None:
        params = [dataclasses.replace(p, start=float(min(max(v, p.lower), p.upper)))
                  for p, v in zip(params, start)]
    return Problem(list(params), exps, dict(problem.options))


def fit(problem, engine, method='trf', starts=8, seed=0, fd_step=0.01, max_nfev=None,
        maxiter=30, popsize=10, smooth=SMOOTH_WINDOWS_S) -> FitResult:
    """Fit ``problem`` on ``engine``; see the module docstring for the methods.

    With trace experiments, the fit runs in stages (``smooth``: the windows [s], coarse to
    fine): first ``method`` on the trace residuals averaged over ``smooth[0]`` (block means
    times sqrt(block), so still of unit variance), then trf on each finer window from the
    previous result, last trf on the samples themselves. Averaging over longer than an
    oscillation's period takes out its phase, so the coarse stages see a smooth cost where
    the samples' cost has narrow valleys (stick-slip). ``stages`` of the result lists them.
    """
    stages = []
    blocks = smoothing_blocks(problem, smooth)
    nfev = failed = 0
    start = None
    for k, (window, per_exp) in enumerate(blocks):
        staged = _with_blocks(problem, per_exp, start)
        res = _fit_stage(staged, engine, method if k == 0 else 'trf', starts, seed, fd_step,
                         max_nfev, maxiter, popsize, label=f'fit ({window * 1e3:g} ms means)',
                         probe=False)
        nfev += res.nfev
        failed += res.failed_runs
        stages.append({'window_s': window, 'method': res.method, 'x': res.x.tolist(),
                       'cost': res.cost, 'nfev': res.nfev, 'message': res.message,
                       'starts': res.starts})
        if res.interrupted:
            res.stages = stages
            res.nfev, res.failed_runs = nfev, failed
            return res
        start = res.x
    final = _fit_stage(_with_blocks(problem, {}, start) if blocks else problem, engine,
                       method if not blocks else 'trf', starts, seed, fd_step, max_nfev,
                       maxiter, popsize)
    if blocks:
        stages.append({'window_s': 0.0, 'method': final.method, 'x': final.x.tolist(),
                       'cost': final.cost, 'nfev': final.nfev, 'message': final.message})
        final.method = method
        final.message = (f'{len(blocks) + 1} stages (trace residuals averaged over '
                         + ', '.join(f'{w * 1e3:g}' for w, _ in blocks)
                         + f' ms, then the samples): {final.message}')
        final.starts = stages[0].get('starts') or final.starts
    final.stages = stages
    final.nfev += nfev
    final.failed_runs += failed
    return final


def _fit_stage(problem, engine, method='trf', starts=8, seed=0, fd_step=0.01, max_nfev=None,
               maxiter=30, popsize=10, label='fit', probe=True) -> FitResult:
    """One stage of :func:`fit`: the method on ``problem`` as it is."""
    from scipy.stats import qmc
    n = len(problem.parameters)
    max_nfev = max_nfev or 30 * (n + 1)
    z_start = np.clip(problem.to_unit(problem.start), 0.0, 1.0)
    ev = Evaluator(problem, engine, label)
    starts_out = []
    offsets = []
    probes = []
    message, converged, interrupted = '', False, False
    z_best = z_start
    try:
        if method == 'multistart':
            k = max(1, int(starts))
            zs = [z_start]
            if k > 1:
                zs += list(qmc.LatinHypercube(d=n, seed=seed).random(k - 1))
            out = engine.map(local_fit_task, [(z, fd_step, max_nfev, not probe) for z in zs],
                             shared=ev.shared, chunk=1, label='starts', unit='fits')
            starts_out = [s for s in out if s is not None]
            if out.interrupted and not starts_out:
                raise FitInterrupted()
            interrupted = out.interrupted
            ev.nfev += sum(s['nfev'] for s in starts_out)
            best = min(starts_out, key=lambda s: s['cost'])
            z_best = np.array(best['z'])
            converged, message = best['status'] > 0, best['message']
        elif method == 'global':
            from scipy.optimize import differential_evolution
            de = differential_evolution(unit_cost, [(0.0, 1.0)] * n, args=(problem,),
                                        workers=_DaskMapper(ev), updating='deferred',
                                        maxiter=maxiter, popsize=popsize, seed=seed,
                                        polish=False, x0=z_start, tol=1e-3)
            sol = _least_squares(ev, de.x, fd_step, max_nfev, not probe)
            z_best, converged = sol.x, sol.status > 0
            message = f'differential evolution ({de.nit} generations), then trf: {sol.message}'
        elif method == 'trf':
            sol = _least_squares(ev, z_start, fd_step, max_nfev, not probe)
            z_best, converged, message = sol.x, sol.status > 0, str(sol.message)
        else:
            raise ValueError(f'unknown method {method!r}')
        r = ev.residuals(z_best)
        jac = ev.jacobian(z_best, fd_step)
        offsets = ev.offsets_at(z_best, fd_step)
        if probe:
            probes = probe_intervals(ev, problem, z_best, r, jac, len(offsets))
    except (FitInterrupted, KeyboardInterrupt):
        interrupted = True
        if ev.best is None:
            z_best, r = z_start, np.full(1, math.nan)
        else:
            z_best, _, r = ev.best
        jac = np.full((r.size, n), math.nan)
        message = 'interrupted: the best point evaluated so far is reported'
        converged = False
    if ev.bar is not None:
        ev.bar.close('(interrupted)' if interrupted else '')
    probes_ok, probe_message = judge_probes(probes, problem.names)
    if not probes_ok:
        converged = False
    return FitResult(z_best, problem.from_unit(z_best), r, jac, 0.5 * float(r @ r),
                     bool(converged), message, ev.nfev, method, starts_out, interrupted,
                     ev.failed, offsets, probes, probes_ok, probe_message)


def probe_intervals(ev, problem, z, r, jac, profiled=0):
    """Cost at z +- PROBE_SE standard errors per parameter against the linear prediction."""
    m, n = jac.shape
    dof = m - n - profiled
    if dof <= 0 or not np.all(np.isfinite(jac)):
        return []
    s2 = float(r @ r) / dof
    jtj = jac.T @ jac
    try:
        cov = s2 * np.linalg.pinv(jtj)
    except np.linalg.LinAlgError:
        return []
    cost0 = 0.5 * float(r @ r)
    points, meta = [], []
    for i in range(n):
        se = math.sqrt(max(cov[i, i], 0.0))
        if not (se > 0 and math.isfinite(se)):
            continue
        for side in (-1.0, 1.0):
            dz = side * PROBE_SE * se
            p = np.array(z, dtype=float)
            p[i] = min(max(p[i] + dz, 0.0), 1.0)
            step = p[i] - z[i]
            if step == 0.0:
                continue
            d = np.zeros(n)
            d[i] = step
            points.append(p)
            meta.append((i, side, step, 0.5 * float(np.sum((jac @ d) ** 2))))
    if not points:
        return []
    out = []
    for (i, side, step, predicted), res in zip(meta, ev.many(points)):
        actual = 0.5 * float(res @ res) - cost0
        out.append({'parameter': problem.names[i], 'side': '+' if side > 0 else '-',
                    'dz': float(step), 'step': float(step * problem.spans[i]),
                    'predicted_rise': predicted, 'actual_rise': actual})
    return out


def judge_probes(probes, names):
    """(ok, message) of the interval probes."""
    lower = [p for p in probes if p['actual_rise'] < -1e-9 * max(1.0, abs(p['predicted_rise']))]
    if lower:
        p = min(lower, key=lambda q: q['actual_rise'])
        return False, (f'not at a minimum: {p["step"]:+.4g} in {p["parameter"]} (two standard '
                       f'errors) lowers the cost by {-p["actual_rise"]:.4g}; the search stopped '
                       f'early or in a non-smooth valley, and the intervals are not valid')
    bad = [p for p in probes if p['predicted_rise'] > 0 and not (
        1.0 / PROBE_RATIO <= p['actual_rise'] / p['predicted_rise'] <= PROBE_RATIO)]
    if bad:
        p = max(bad, key=lambda q: abs(math.log(max(q['actual_rise'], 1e-300)
                                                / q['predicted_rise'])))
        return False, ("the cost is not quadratic at the intervals' scale: "
                       f'{p["step"]:+.4g} in {p["parameter"]} (two standard errors) raises it by '
                       f'{p["actual_rise"]:.4g} where the linearisation predicts '
                       f'{p["predicted_rise"]:.4g} (a non-smooth objective, e.g. stick-slip); '
                       f'the intervals are not valid')
    return True, ''
