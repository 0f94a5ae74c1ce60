# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Parameter uncertainty from the Jacobian at the optimum, and identifiability warnings.

With weighted residuals r (each divided by its stated uncertainty) and their Jacobian J with
respect to the parameters, the covariance of the estimate is

    C = s^2 (J^T J)^-1,    s^2 = r^T r / (m - n)

(m residuals, n parameters; J^T W J with W = diag(1/u^2) is J^T J of the weighted residuals;
the residual variance s^2 rescales the stated uncertainties to the scatter actually found).
With m <= n there is no residual variance: s^2 = 1 (the stated uncertainties are taken as
they are), and the report says so. Beside them the report gives the intervals with s^2 = 1
(the stated uncertainties taken as they are): with s^2 < 1, the data scatter less than the
stated uncertainties and the scaled intervals are the narrower ones. 95 % intervals use
Student's t with m - n degrees of freedom (the normal quantile 1.96 without them).

Profiled time offsets (trace experiments with ``align: offset``): the residuals the optimiser
sees are those with the lag L minimised out, r_p(theta) = r(theta, L*(theta)); the Jacobian of
r_p by finite differences is then (I - P_L) J_theta (P_L the projection on dr/dL), whose
(J_p^T J_p)^-1 is the theta block of the full (theta, L) inverse: the intervals of theta
include the uncertainty of the unknown command time. The lag's own variance is
s^2 / c + g C g^T, c = sum (dr/dL)^2 and g = dL*/dtheta (the other block of the same
inverse); each profiled lag takes one degree of freedom.

Identifiability: a pair with |correlation| > 0.95 cannot be separated by the data; the
condition number of J with its columns scaled to unit length (Belsley's collinearity
diagnostic, independent of the parameters' units) above 30 marks a near-singular J, and the
parameters dominating its weakest direction are named. A parameter without any effect on the
residuals (a zero column) is reported as such and left out of the other parameters'
covariance (its own standard error is infinite).
"""

import math

import numpy as np

CORRELATION_LIMIT = 0.95
CONDITION_LIMIT = 30.0
WEAK_DIRECTION_SHARE = 0.3


def uncertainty(jac, residuals, x, names, offsets=(), spans=None):
    """Standard errors, 95 % intervals, correlations and warnings (JSON-ready dict).

    Parameters
    ----------
    jac : ndarray, shape (m, n)
        d r / d theta in physical units of the parameters.
    residuals : ndarray, shape (m,)
        Weighted residuals at the optimum.
    x : ndarray, shape (n,)
        Estimate [physical units].
    names : list of str
    offsets : list of dict, optional
        Profiled lags (:attr:`~hydraulic_axis.fit.solve.FitResult.offsets`); ``spans``: the
        parameters' bound spans, to turn their unit-cube gradients into physical ones.
    """
    from scipy import stats
    jac = np.asarray(jac, dtype=float)
    r = np.asarray(residuals, dtype=float)
    m, n = jac.shape
    offsets = list(offsets or [])
    dof = m - n - len(offsets)
    notes = []
    if dof > 0:
        s2 = float(r @ r) / dof
        q = float(stats.t.ppf(0.975, dof))
    else:
        s2, q = 1.0, 1.959963984540054
        notes.append(f'{m} residuals for {n} parameters: no residual variance; the stated '
                     f'uncertainties are used as they are (s^2 = 1) and 1.96 for 95 %')
    norms = np.linalg.norm(jac, axis=0)
    live = np.flatnonzero(norms > 0)
    dead = [names[i] for i in range(n) if not norms[i] > 0]
    cov = np.full((n, n), math.inf)
    condition = math.inf
    vt = np.zeros((0, 0))
    if live.size:
        scaled = jac[:, live] / norms[live]
        sv, vt = np.linalg.svd(scaled, full_matrices=False)[1:]
        condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
        if sv[-1] > 0:
            inner = (vt.T / sv ** 2) @ vt
            cov[np.ix_(live, live)] = s2 * inner / np.outer(norms[live], norms[live])
    se = np.sqrt(np.diag(cov))
    with np.errstate(divide='ignore', invalid='ignore'):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, math.nan)
    warnings = []
    for name in dead:
        warnings.append(f'{name} has no effect on the residuals: the data cannot determine it')
    pairs = []
    for i in range(n):
        for j in range(i + 1, n):
            c = corr[i, j]
            if math.isfinite(c) and abs(c) > CORRELATION_LIMIT:
                pairs.append({'a': names[i], 'b': names[j], 'correlation': float(c)})
                warnings.append(f'{names[i]} and {names[j]} cannot be separated by the data '
                                f'(correlation {c:+.3f}; |corr| > {CORRELATION_LIMIT})')
    weak = []
    if live.size and condition > CONDITION_LIMIT:
        direction = vt[-1] / np.linalg.norm(vt[-1])
        weak = [names[live[k]] for k in range(live.size)
                if abs(direction[k]) > WEAK_DIRECTION_SHARE]
        warnings.append(f'the Jacobian is near-singular (condition number {condition:.3g} of '
                        f'the column-scaled J > {CONDITION_LIMIT:g}); its weakest direction '
                        f'combines {", ".join(weak)}')
    rows = []
    for i, name in enumerate(names):
        e = float(se[i]) if math.isfinite(se[i]) else math.inf
        e1 = e / math.sqrt(s2) if s2 > 0 else math.inf
        rows.append({'name': name, 'value': float(x[i]), 'std_error': e,
                     'ci95_low': float(x[i] - q * e), 'ci95_high': float(x[i] + q * e),
                     'relative_std_error': e / abs(x[i]) if x[i] != 0 else math.inf,
                     'std_error_stated': e1, 'ci95_stated_low': float(x[i] - q * e1),
                     'ci95_stated_high': float(x[i] + q * e1)})
    lag_rows = []
    for entry in offsets:
        grad = np.asarray(entry.get('lag_gradient_unit', [math.nan] * n), dtype=float)
        if spans is not None:
            grad = grad / np.asarray(spans, dtype=float)
        c = float(entry.get('curvature', 0.0))
        var = s2 / c if c > 0 else math.inf
        used = np.abs(grad) > 0
        if np.any(used):
            sub = cov[np.ix_(used, used)]
            extra = float(grad[used] @ sub @ grad[used]) if np.all(np.isfinite(sub)) \
                and np.all(np.isfinite(grad[used])) else math.inf
            var += extra
        if not np.all(np.isfinite(grad)):
            var = math.inf
        e = math.sqrt(var) if math.isfinite(var) else math.inf
        lag = float(entry['lag_s'])
        lag_rows.append({'experiment': entry.get('name', ''), 'lag_s': lag, 'std_error_s': e,
                         'ci95_low_s': lag - q * e, 'ci95_high_s': lag + q * e,
                         'reference_time_s': entry.get('reference_time_s'),
                         'command_time_s': (entry['reference_time_s'] - lag
                                            if entry.get('reference_time_s') is not None
                                            else None)})
    return {'parameters': rows, 'correlation': corr.tolist(), 'names': list(names),
            'offsets': lag_rows,
            'condition_number': condition, 'residual_variance': s2, 'dof': dof,
            't_quantile': q, 'unseparable_pairs': pairs, 'weak_direction': weak,
            'warnings': warnings, 'notes': notes}
