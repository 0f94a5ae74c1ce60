# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Residuals of the model against the experiments, each weighted by its stated uncertainty.

For experiment e with parameter values theta:

- feature residuals ``(f_model(theta) - f_measured) / u_f`` for the chosen features, ``u_f``
  the uncertainty the features file states (for a measured trace: the tolerances file);
- trace residuals ``(y_model(t_i; theta) - y_measured(t_i)) / sigma_y`` at the measured
  samples ``t_i`` from 50 ms before the valve-opening edge to the end of the simulated time.
  How the clocks are aligned is the experiment's ``align`` (problem.py): ``valve`` - the
  measured command edge on the model's, the model interpolated linearly; ``offset`` (no valve
  column) - the lag ``L`` of the measurement's pressure rise after the command is profiled:
  for each theta, ``L`` minimises the trace residuals with the model's transducer output (at
  the simulation's own samples, no logger resampling) read off a cubic spline at
  ``L + t_i - t_rise``; ``pressure`` - each trace's pressure rise on the other's.

Before features and residuals, the model's trace passes through the measurement's
instruments, exactly as ``compare`` does: :func:`hydraulic_axis.compare.sense`, the
transducer + data-logger model of the ``sensor:`` section of the features file (for a
measured trace: of the tolerances file), logger instants anchored on the applied
valve-opening edge. ``sensor: {model: none, sample_rate_hz: 0}`` there gives ideal sensors.

A model run that fails (a parameter combination the model rejects, no valve edge, a feature
that cannot be extracted) gives residuals of :data:`~hydraulic_axis.fit.problem.PENALTY` for
that entry, so that optimisers are pushed away from it, and is counted in the result.
"""

import math

import numpy as np

from hydraulic_axis.compare.features import find_opening
from hydraulic_axis.errors import UserError
from hydraulic_axis.fit.problem import PENALTY


class SampledProgram:
    """The valve program evaluated once on the output grid k*dt; calls look the value up.

    ``simulate`` asks the command at every output time; the program does not change with
    the parameters, so a fit or sweep evaluates it once per experiment.
    """

    def __init__(self, program, dt, duration):
        m = int(round(duration / dt)) + 1
        self.dt = dt
        self.values = [float(program(k * dt)) for k in range(m)]

    def __call__(self, t):
        k = int(round(t / self.dt))
        return self.values[min(max(k, 0), len(self.values) - 1)]


def _command(exp):
    cached = getattr(exp, '_sampled', None)
    if cached is None:
        cached = SampledProgram(exp.program, exp.dt, exp.duration)
        exp._sampled = cached
    return cached


def simulate_raw(exp, values):
    """The model's own trace (compare Recording, transducer integrated inside the model).

    Raises UserError (ParamError) when the parameter combination is invalid.
    """
    from hydraulic_axis.compare.loaders import from_model
    from hydraulic_axis.model import Params, simulate
    params = Params.from_flat(dict(exp.base_flat, **values))
    sensor = getattr(exp.measurement, 'sensor', None)
    if sensor is not None:
        params = sensor.in_model(params)   # the transducer in the model: exact at any dt
    return from_model(simulate(params, _command(exp), exp.duration, exp.dt), source=exp.name)


def sense_model(exp, raw):
    """``raw`` as the measurement's instruments record it (transducer + logger)."""
    from hydraulic_axis.compare import sense
    return sense(raw, exp.measurement, 'valve', exp.program.on_time)


def simulate_experiment(exp, values):
    """Run the model for ``exp`` with the flat overrides ``values``; return a compare Recording
    as the measurement's instruments record it.

    Raises UserError (ParamError) when the parameter combination is invalid.
    """
    return sense_model(exp, simulate_raw(exp, values))


#: align offset: coarse grid step of the lag search [s]
OFFSET_GRID_S = 2.5e-4


def _interpolant(t, fine, raw, sensor, signal):
    """The model's reading of ``signal`` between its samples, C1 or smoother.

    A first-order transducer integrated in the model knows its own slope at every sample,
    dy/dt = (p - y) / tau: a cubic Hermite spline through values and those slopes (exact
    derivatives where the timing information is, the steep rises). Otherwise a cubic spline.
    """
    from scipy.interpolate import CubicHermiteSpline, CubicSpline

    from hydraulic_axis.compare.sensor import LN9, PRESSURES
    source = PRESSURES[sensor.location].get(signal)
    y = np.asarray(fine[signal], dtype=float)
    if (source and sensor.model == 'first_order' and raw.has(source)
            and raw.has(f'{signal}_sensor') and sensor.matches(raw.sensor)
            and fine.t.size == raw.t.size):
        tau = sensor.rise_time / LN9
        slope = (np.asarray(raw[source], dtype=float) - y) / tau
        return CubicHermiteSpline(t, y, slope)
    return CubicSpline(t, y)


def profile_offset(exp, raw, lag0, block=1):
    """Recording residuals with the lag L profiled out (``align: offset``).

    ``raw``: the model's own trace; ``lag0``: the model's lag from its command edge to the
    reference edge (the start of the search); ``block`` > 1: the lag minimises the block means
    of the residuals (a coarse stage), which are returned. Returns (residuals, L, c,
    t_command) with c = sum (dr/dL)^2 at the optimum (for the lag's interval) and t_command
    the model's command edge on its clock.
    """
    import dataclasses

    from hydraulic_axis.compare.features import find_opening
    from hydraulic_axis.fit.problem import OFFSET_SEARCH_S
    t_cmd = find_opening(raw, 'valve', exp.program.on_time)[0]
    sensor = dataclasses.replace(exp.measurement.sensor, sample_rate=0.0)
    fine = sensor.apply(raw, t_cmd)
    t = fine.t - t_cmd
    splines = [(_interpolant(t, fine, raw, sensor, s), exp.trace_values[s], exp.sigma[s])
               for s in exp.signals]
    rel = exp.trace_times
    lo_limit = float(t[0] - rel[0])
    hi_limit = float(t[-1] - rel[-1])

    n_rel = rel.size

    def means(parts):
        r = np.concatenate(parts)
        return _block_mean(r, n_rel, block) if block > 1 else r

    def resid(lag, deriv=False):
        r = means([(spl(lag + rel) - y) / sd for spl, y, sd in splines])
        if not deriv:
            return r
        return r, means([spl(lag + rel, 1) / sd for spl, _, sd in splines])

    def cost(lag):
        r = resid(lag)
        return float(r @ r)

    lo = max(lag0 - OFFSET_SEARCH_S, lo_limit)
    hi = min(lag0 + OFFSET_SEARCH_S, hi_limit)
    if not lo < hi:
        raise ValueError(f'{exp.name}: the lag search leaves the simulated time')
    grid = np.linspace(lo, hi, int(round((hi - lo) / OFFSET_GRID_S)) + 1)
    costs = [cost(g) for g in grid]
    k = int(np.argmin(costs))
    lag, best = float(grid[k]), costs[k]
    a, b = float(grid[max(k - 1, 0)]), float(grid[min(k + 1, grid.size - 1)])
    for _ in range(30):             # Gauss-Newton in the bracket, step halved if uphill
        r, d = resid(lag, True)
        dd = float(d @ d)
        if not dd > 0:
            break
        step = -float(d @ r) / dd
        for _ in range(20):
            trial = min(max(lag + step, a), b)
            c_trial = cost(trial)
            if c_trial <= best:
                break
            step *= 0.5
        else:
            break
        moved = abs(trial - lag)
        lag, best = trial, c_trial
        if moved < 1e-12:
            break
    r, d = resid(lag, True)
    return r, lag, float(d @ d), t_cmd


def model_features(exp, trace):
    """Features of a simulated trace, extracted the way the measurement's were."""
    from hydraulic_axis.compare import extract
    cond = exp.measurement.conditions
    edge = exp.edge if exp.has_trace else 'valve'
    end = 'position' if not exp.has_trace or exp.trace.has('x') else 'pressure'
    return extract(trace, edge=edge, end=end, valve_open_s=cond['valve_open_s'],
                   on_time_s=exp.program.on_time)


def evaluate(exp, values, keep_trace=False):
    """One model run of ``exp``: dict with residuals, features, status (never raises on model
    failure; UserError from the model becomes ``ok=False`` and penalty residuals).
    """
    n_feat = len(exp.features) if exp.uses_features else 0
    block = int(exp.smooth_block or 1)
    n_trace = len(exp.signals) * (len(exp.trace_times) // block) if exp.uses_trace else 0
    result = {'ok': True, 'error': '', 'features': {}, 'residuals': None, 'offset': None}
    try:
        raw = simulate_raw(exp, values)
        trace = sense_model(exp, raw)
        feats = model_features(exp, trace)
        trace_parts = []
        if exp.profiles_offset:
            t_ref = feats.events.t_open
            lag0 = t_ref - find_opening(raw, 'valve', exp.program.on_time)[0]
            r, lag, curvature, t_cmd = profile_offset(exp, raw, lag0, block)
            trace_parts.append(r)
            result['offset'] = {'name': exp.name, 'lag_s': lag, 'curvature': curvature,
                                'reference_time_s': exp.reference_time}
            shift = t_cmd + lag
        elif exp.uses_trace:
            shift = feats.events.t_open if exp.reference_edge == exp.edge else \
                find_opening(trace, exp.reference_edge, exp.program.on_time)[0]
            t_model = trace.t - shift
            for name in exp.signals:
                y = np.interp(exp.trace_times, t_model, trace[name])
                trace_parts.append((y - exp.trace_values[name]) / exp.sigma[name])
    except (UserError, ValueError) as exc:
        result.update(ok=False, error=str(exc).splitlines()[0],
                      residuals=np.full(n_feat + n_trace, PENALTY))
        return result
    result['features'] = dict(feats.values)
    parts = []
    if exp.uses_features:
        r = np.empty(n_feat)
        for i, (name, measured, tol) in enumerate(exp.feature_targets()):
            sim = feats.values.get(name, math.nan)
            r[i] = (sim - measured) / tol if math.isfinite(sim) else PENALTY
        parts.append(r)
    if block > 1 and not exp.profiles_offset:  # the profile returns block means already
        trace_parts = [_block_mean(r, len(exp.trace_times), block) for r in trace_parts]
    parts += trace_parts
    result['residuals'] = np.concatenate(parts) if parts else np.zeros(0)
    if keep_trace:
        result['trace'] = trace
        result['events'] = feats.events
        if exp.uses_trace:
            result['time_shift'] = shift
    return result


def _block_mean(r, k, block):
    """Per signal (k residuals each), means over ``block`` samples times sqrt(block)."""
    out = []
    for i in range(r.size // k):
        part = r[i * k:(i + 1) * k]
        n = part.size // block
        out.append(part[:n * block].reshape(n, block).mean(axis=1) * math.sqrt(block))
    return np.concatenate(out)


def residual_labels(exp):
    """One label per residual of :func:`evaluate` (``exp:feature`` or ``exp:signal``)."""
    labels = []
    if exp.uses_features:
        labels += [f'{exp.name}:{name}' for name in exp.features]
    if exp.uses_trace:
        for name in exp.signals:
            labels += [f'{exp.name}:{name}'] * len(exp.trace_times)
    return labels


def problem_residuals(problem, x):
    """Residual vector of all experiments at parameter values ``x`` (physical units) and the
    per-experiment results (features, status).
    """
    values = {p.name: float(v) for p, v in zip(problem.parameters, x)}
    results = [evaluate(exp, values) for exp in problem.experiments]
    return np.concatenate([r['residuals'] for r in results]), results


def unit_residuals(z, problem):
    """Residuals at the point ``z`` of the unit cube (the optimisers' coordinates); the
    profiled lags (``offsets``: one per experiment with ``align: offset``, NaN where the model
    failed)."""
    r, results = problem_residuals(problem, problem.from_unit(np.clip(z, 0.0, 1.0)))
    offsets = [res['offset'] for res, exp in zip(results, problem.experiments)
               if exp.profiles_offset]
    return {'r': r, 'failed': sum(not res['ok'] for res in results),
            'features': [res['features'] for res in results], 'offsets': offsets}


def unit_cost(z, problem):
    """0.5 * sum of squared residuals at ``z`` (unit cube), for global methods."""
    r = unit_residuals(z, problem)['r']
    return 0.5 * float(r @ r)
