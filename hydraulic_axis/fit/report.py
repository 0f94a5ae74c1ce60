# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The fit's outputs: fitted params file, report.json, report.md and residuals.png."""

import json
import math
from pathlib import Path

import numpy as np

from hydraulic_axis.fit.objective import evaluate
from hydraulic_axis.fit.paramsfile import params_yaml

BAR = 1e5
AT_BOUND = 1e-3
#: residual variance above which the model is taken not to fit the data (exit status 1)
S2_LIMIT = 2.0


def _experiment_rows(exp, before, after):
    rows = []
    for name, measured, tol in exp.feature_targets():
        b = before['features'].get(name, math.nan)
        a = after['features'].get(name, math.nan)
        rows.append({'name': name, 'measured': measured, 'uncertainty': tol,
                     'basis': exp.measurement.features[name].basis,
                     'before': b, 'after': a,
                     'within_before': bool(math.isfinite(b) and abs(b - measured) <= tol),
                     'within_after': bool(math.isfinite(a) and abs(a - measured) <= tol)})
    return rows


def stick_phases(trace, events):
    """How often the model's piston stops again after moving during the stroke (stick-slip):
    0 for a smooth stroke. Stopped: |v| below 2 % of its 90th percentile over the stroke;
    moving: above half of it."""
    if trace is None or events is None or not trace.has('v'):
        return 0
    t, v = trace.t, np.abs(np.asarray(trace['v'], dtype=float))
    sel = (t >= events.t_open) & (t <= events.stroke_end - 5e-3)
    vs = v[sel]
    if vs.size < 10:
        return 0
    top = float(np.percentile(vs, 90))
    if not top > 0:
        return 0
    count, moved = 0, False
    for value in vs:
        if value > 0.5 * top:
            moved = True
        elif moved and value < 0.02 * top:
            count += 1
            moved = False
    return count


def _trace_rms(exp, res):
    if not exp.uses_trace or res['residuals'] is None:
        return {}
    n_feat = len(exp.features) if exp.uses_features else 0
    r = res['residuals'][n_feat:]
    k = len(exp.trace_times)
    return {s: float(np.sqrt(np.mean(r[i * k:(i + 1) * k] ** 2)))
            for i, s in enumerate(exp.signals)}


def build(problem, result, unc, elapsed, workers):
    """Everything the report says, as a JSON-ready dict; ``exit_code`` 0 / 1 as compare."""
    start = {p.name: p.start for p in problem.parameters}
    fitted = {p.name: float(v) for p, v in zip(problem.parameters, result.x)}
    exps = []
    within_all = True
    reasons = []   # why the exit status is 1: the report's first warnings
    evaluated = []
    sticks = {}
    for exp in problem.experiments:
        before = evaluate(exp, start, keep_trace=True)
        after = evaluate(exp, fitted, keep_trace=True)
        evaluated.append((exp, before, after))
        phases = stick_phases(after.get('trace'), after.get('events'))
        if phases >= 2:
            sticks[exp.name] = phases
        rows = _experiment_rows(exp, before, after)
        within_all &= all(r['within_after'] for r in rows) and after['ok']
        if not after['ok']:
            reasons.append(f'{exp.name}: the model fails at the fitted values '
                           f'({after["error"]})')
        for r in rows:
            if not r['within_after']:
                role = ('a fitted feature' if exp.uses_features else
                        'reported, not fitted: the fit used the trace')
                reasons.append(f'{exp.name}: {r["name"]} = {_g(r["after"])} at the fitted '
                               f'values, measured {_g(r["measured"])} +- {_g(r["uncertainty"])}'
                               f': outside its uncertainty ({role})')
        exps.append({'name': exp.name, 'source': exp.source, 'measurement':
                     str(exp.trace.source) if exp.has_trace else exp.measurement.path,
                     'use': exp.use, 'align': exp.align if exp.uses_trace else None,
                     'duration_s': exp.duration, 'dt_s': exp.dt,
                     'program': repr(exp.program),
                     'sensor': exp.measurement.sensor.describe(),
                     'features': rows, 'trace_rms_before': _trace_rms(exp, before),
                     'trace_rms_after': _trace_rms(exp, after),
                     'sigma': exp.sigma, 'model_ok_after': after['ok'],
                     'model_error_after': after['error']})
    params = []
    for i, p in enumerate(problem.parameters):
        row = dict(unc['parameters'][i]) if unc else {'name': p.name, 'value': fitted[p.name]}
        z = result.z[i]
        row.update(start=p.start, lower=p.lower, upper=p.upper,
                   at_bound=bool(z <= AT_BOUND or z >= 1 - AT_BOUND))
        params.append(row)
    warnings = list(unc['warnings']) if unc else []
    for row in params:
        if row['at_bound']:
            warnings.append(f'{row["name"]} ended at a bound ({row["value"]:g}); its interval '
                            f'assumes an interior optimum and is not valid there')
    first = []   # the reasons of an exit status 1, in this order, before every other warning
    s2 = unc['residual_variance'] if unc else None
    fits_data = None
    if unc and unc['dof'] > 0:
        fits_data = bool(s2 <= S2_LIMIT)
        if not fits_data:
            first.append(f'the model does not fit the data: residual variance s^2 = '
                         f'{s2:.3g} > {S2_LIMIT:g} (the residuals are {math.sqrt(s2):.2g} '
                         f'times the stated uncertainties); the intervals are not to be '
                         f'trusted')
    for name, phases in sticks.items():
        first.append(f'{name}: the model sticks and slips at the fitted values ({phases} '
                     f'stops during the stroke): the residuals change abruptly with the '
                     f'parameters, the cost is not smooth and the intervals are not to be '
                     f'trusted')
    if not result.probes_ok:
        first.append(result.probe_message
                     or 'the interval probes failed: the intervals are not valid')
    if result.interrupted:
        first.append('interrupted: the best point evaluated so far, not an optimum')
    elif not result.converged and result.probes_ok:   # failed probes: said above
        first.append(f'not converged: {result.message or "the method stopped early"}')
    intervals_valid = bool(result.probes_ok and not sticks)
    exit_code = 0 if (result.converged and within_all and not result.interrupted
                      and fits_data is not False and intervals_valid) else 1
    warnings = first + reasons + warnings
    if exit_code == 1 and not first + reasons:   # never an exit status 1 without its reason
        warnings.insert(0, 'exit status 1: see report.json (converged, within_tolerance, '
                           'model_fits_data, intervals_valid)')
    if result.stop_status is not None:   # stopped early: the command's status (cli)
        exit_code = result.stop_status
    return {'format': 'hydraulic_axis.fit_report', 'version': 1,
            'method': result.method, 'message': result.message,
            'converged': result.converged, 'interrupted': result.interrupted,
            'within_tolerance': bool(within_all), 'model_fits_data': fits_data,
            'residual_variance_limit': S2_LIMIT, 'intervals_valid': intervals_valid,
            'stick_slip': sticks, 'probes': result.probes, 'stages': result.stages,
            'exit_code': exit_code,
            'cost': result.cost, 'simulations': result.nfev,
            'failed_simulations': result.failed_runs, 'wall_time_s': elapsed,
            'workers': workers, 'parameters': params,
            'correlation': unc['correlation'] if unc else None,
            'condition_number': unc['condition_number'] if unc else None,
            'residual_variance': unc['residual_variance'] if unc else None,
            'dof': unc['dof'] if unc else None, 'warnings': warnings,
            'time_offsets': unc['offsets'] if unc else [],
            'notes': (unc['notes'] if unc else []),
            'starts': result.starts, 'experiments': exps}, evaluated


def clean_json(obj):
    """``obj`` with NaN/inf floats as None and numpy scalars as Python values (for JSON)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: clean_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean_json(v) for v in obj]
    if isinstance(obj, np.generic):
        return clean_json(obj.item())
    return obj


def _g(value, digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return 'n/a'
    return f'{value:.{digits}g}'


def markdown(report) -> str:
    verdict = ('converged, every fitted feature within its uncertainty'
               if report['exit_code'] == 0 else
               'interrupted' if report['interrupted'] else
               'not converged: the intervals are not valid' if not report['converged'] else
               'stick-slip: the cost is not smooth, the intervals are not to be trusted'
               if report.get('stick_slip') else
               'the model does not fit the data (s^2 > '
               f'{report["residual_variance_limit"]:g}): the intervals are not to be trusted'
               if report.get('model_fits_data') is False else
               'converged, but some features stay outside their uncertainty')
    lines = ['# Fit report', '',
             f'Method {report["method"]}: {report["message"]}', '',
             f'Result: **{verdict}** (exit status {report["exit_code"]}); cost '
             f'0.5 sum r^2 = {_g(report["cost"])}, {report["simulations"]} simulations '
             f'({report["failed_simulations"]} rejected by the model) on '
             f'{report["workers"]} workers in {report["wall_time_s"]:.1f} s.', '',
             '## Parameters', '',
             '| parameter | start | fitted | std. error | 95 % interval | '
             '95 % with s^2 = 1 | bounds |',
             '|---|---|---|---|---|---|---|']
    for p in report['parameters']:
        ci = (f'{_g(p.get("ci95_low"))} .. {_g(p.get("ci95_high"))}'
              if p.get('std_error') is not None else 'n/a')
        ci1 = (f'{_g(p.get("ci95_stated_low"))} .. {_g(p.get("ci95_stated_high"))}'
               if p.get('std_error_stated') is not None else 'n/a')
        lines.append(f'| {p["name"]} | {_g(p["start"])} | {_g(p["value"])}'
                     f'{" (at bound)" if p["at_bound"] else ""} | {_g(p.get("std_error"))} | '
                     f'{ci} | {ci1} | {_g(p["lower"])} .. {_g(p["upper"])} |')
    lines.append('')
    if report['dof'] is not None:
        lines.append(f'Intervals: (J^T W J)^-1 scaled by the residual variance '
                     f's^2 = {_g(report["residual_variance"])} ({report["dof"]} degrees of '
                     f'freedom); condition number of the column-scaled Jacobian '
                     f'{_g(report["condition_number"])}.')
        lines.append('')
    if report.get('time_offsets'):
        lines += ["Time offsets (align offset: the valve command time on the measurement's "
                  'clock, a profiled parameter):', '',
                  '| experiment | command at [s] | 95 % [s] | lag of the reference edge [ms] |',
                  '|---|---|---|---|']
        for o in report['time_offsets']:
            half = o['lag_s'] - o['ci95_low_s']
            cmd = o.get('command_time_s')
            lines.append(f'| {o["experiment"]} | {_g(cmd, 7)} | '
                         f'{_g(cmd - half, 7) if cmd is not None else "n/a"} .. '
                         f'{_g(cmd + half, 7) if cmd is not None else "n/a"} | '
                         f'{_g(o["lag_s"] * 1e3, 5)} +- {_g(half * 1e3, 3)} |')
        lines.append('')
    if report.get('stages'):
        lines += ['Stages (trace residuals averaged over a window, then the samples):', '',
                  '| window | method | cost | simulations | result |', '|---|---|---|---|---|']
        for st in report['stages']:
            lines.append(f'| {st["window_s"] * 1e3:g} ms | {st["method"]} | {_g(st["cost"])} | '
                         f'{st["nfev"]} | ' + ', '.join(_g(v, 6) for v in st['x']) + ' |')
        lines.append('')
    if report.get('probes'):
        lines += ['Interval probes (cost at +- 2 standard errors against the linearisation):',
                  '', '| parameter | step | predicted rise | actual rise |', '|---|---|---|---|']
        for pr in report['probes']:
            lines.append(f'| {pr["parameter"]} | {pr["step"]:+.4g} | '
                         f'{_g(pr["predicted_rise"])} | {_g(pr["actual_rise"])} |')
        lines.append('')
    for note in report['notes']:
        lines += [f'Note: {note}', '']
    if report['warnings']:
        lines += ['## Warnings', ''] + [f'- {w}' for w in report['warnings']] + ['']
    if report['correlation'] is not None:
        names = [p['name'] for p in report['parameters']]
        lines += ['## Correlation matrix', '', '| | ' + ' | '.join(names) + ' |',
                  '|---' * (len(names) + 1) + '|']
        for name, row in zip(names, report['correlation']):
            lines.append(f'| {name} | ' + ' | '.join(
                'n/a' if c is None or not math.isfinite(c) else f'{c:+.3f}' for c in row)
                + ' |')
        lines.append('')
    for exp in report['experiments']:
        lines += [f'## Experiment {exp["name"]}', '',
                  f'Measurement {exp["measurement"]}, model {exp["source"]}, '
                  f'{exp["duration_s"]:g} s at {exp["dt_s"] * 1e3:g} ms, {exp["program"]}, '
                  f'model pressures as recorded by: {exp["sensor"]}; '
                  f'fitted to {exp["use"]}.', '',
                  '| feature | basis | measured | +- | before | after | within (before/after) |',
                  '|---|---|---|---|---|---|---|']
        for r in exp['features']:
            lines.append(f'| {r["name"]} | {r["basis"]} | {_g(r["measured"])} | '
                         f'{_g(r["uncertainty"], 3)} | {_g(r["before"])} | {_g(r["after"])} | '
                         f'{"yes" if r["within_before"] else "no"} / '
                         f'{"yes" if r["within_after"] else "no"} |')
        if exp['trace_rms_after']:
            lines += ['', 'Trace residuals, RMS in units of the stated sigma: ' + ', '.join(
                f'{s} {exp["trace_rms_before"][s]:.3g} -> {exp["trace_rms_after"][s]:.3g} '
                f'(sigma {exp["sigma"][s]:g})' for s in exp['trace_rms_after'])]
        if not exp['model_ok_after']:
            lines += ['', f'The model rejected the fitted set: {exp["model_error_after"]}']
        lines.append('')
    return '\n'.join(lines)


def plot(evaluated, path) -> None:
    """:func:`residuals_figure` written to path (PNG)."""
    import matplotlib.pyplot as plt
    fig = residuals_figure(evaluated)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def residuals_figure(evaluated):
    """Residual plots: normalised feature residuals before/after, traces where measured; a
    model pressure beyond the pressure panel is marked at its edge with its value."""
    from hydraulic_axis.compare.plot import _mark_clipped
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    n = len(evaluated)
    fig, axes = plt.subplots(n, 2, figsize=(13, 4 * n), squeeze=False,
                             constrained_layout=True)
    for row, (exp, before, after) in zip(axes, evaluated):
        ax = row[0]
        targets = exp.feature_targets()
        if targets:
            names = [t[0] for t in targets]
            pos = np.arange(len(names))

            def norm(res):
                return [(res['features'].get(nm, math.nan) - m) / u for nm, m, u in targets]
            ax.bar(pos - 0.2, norm(before), 0.4, label='start values', color='0.6')
            ax.bar(pos + 0.2, norm(after), 0.4, label='fitted', color='tab:blue')
            ax.axhspan(-1, 1, color='tab:green', alpha=0.15, label='within uncertainty')
            ax.set_xticks(pos, names, rotation=35, ha='right')
            ax.set(ylabel='(model - measured) / uncertainty',
                   title=f'{exp.name}: feature residuals')
            ax.axhline(0, color='k', lw=0.8)
            ax.legend(fontsize=8)
        else:
            ax.axis('off')
        ax = row[1]
        if exp.has_trace and 'trace' in after:
            for s, colour in zip(exp.signals, ('tab:blue', 'tab:orange', 'tab:green',
                                               'tab:red', 'tab:purple', 'tab:brown')):
                scale = BAR if s.startswith('p_') else 1.0
                ax.plot(exp.trace_times, exp.trace_values[s] / scale, color=colour, lw=0.6,
                        alpha=0.6, label=f'{s} measured')
                for res, ls, lab in ((before, ':', 'start'), (after, '-', 'fitted')):
                    if 'trace' in res:
                        t = res['trace'].t - res.get('time_shift', res['events'].t_open)
                        ax.plot(t, res['trace'][s] / scale, color=colour, ls=ls, lw=1.0,
                                label=f'{s} {lab}')
            how = {'offset': 'on the fitted time offset', 'valve': 'on the valve command edge',
                   'pressure': 'on the pressure rise'}[exp.align]
            ax.set(xlabel='t - t_ref [s] (measured reference edge)',
                   ylabel='bar (pressures) / SI', title=f'{exp.name}: traces aligned {how}')
            ax.legend(fontsize=7, ncol=2)
            ax.grid(True, alpha=0.3)
        elif 'trace' in after:
            tr = after['trace']
            tb = before['trace'] if 'trace' in before else None
            for s, colour in (('p_a', 'tab:blue'), ('p_b', 'tab:orange')):
                if tb is not None:
                    ax.plot(tb.t, tb[s] / BAR, color=colour, ls=':', lw=1.0,
                            label=f'{s} start')
                ax.plot(tr.t, tr[s] / BAR, color=colour, lw=1.0, label=f'{s} fitted')
            ax.set(xlabel='t [s]', ylabel='p [bar]', ylim=(-2, 25),
                   title=f'{exp.name}: model pressures (features file: no measured trace)')
            _mark_clipped(ax, (float(tr.t[0]), float(tr.t[-1])))
            ax.legend(fontsize=8)
            ax.grid(True, alpha=0.3)
        else:
            ax.axis('off')
    return fig


def write(problem, result, unc, elapsed, workers, out_dir, base_params, command=''):
    """Write fitted_params.yaml, report.json, report.md, residuals.png; return (report, paths)."""
    from hydraulic_axis.model import Params
    out = Path(out_dir)
    report, evaluated = build(problem, result, unc, elapsed, workers)
    fitted = {p.name: float(v) for p, v in zip(problem.parameters, result.x)}
    params = Params.from_flat(fitted, base=base_params)
    comments = {}
    for p in report['parameters']:
        if p.get('std_error') is not None and math.isfinite(p.get('std_error', math.nan)):
            comments[p['name']] = (f'fitted; 95 % interval {p["ci95_low"]:.6g} .. '
                                   f'{p["ci95_high"]:.6g}'
                                   + (' (at bound)' if p['at_bound'] else ''))
        else:
            comments[p['name']] = 'fitted; no interval (see report.md)'
    header = ['Parameters fitted by hydraulic-axis fit (hydraulic_axis.fit); all model',
              'parameters, ROS params-file form: plant_node --ros-args --params-file FILE,',
              'hydraulic-axis simulate --params FILE.',
              f'Base: {problem.experiments[0].source}; method {result.method}; '
              f'{"converged" if result.converged else "NOT converged"}'
              + ('; INTERRUPTED' if result.interrupted else '') + '.']
    if command:
        header.append(f'Command: {command}')
    paths = {'params': out / 'fitted_params.yaml', 'json': out / 'report.json',
             'md': out / 'report.md', 'png': out / 'residuals.png'}
    paths['params'].write_text(params_yaml(params, header, comments), encoding='utf-8')
    paths['json'].write_text(json.dumps(clean_json(report), indent=2) + '\n', encoding='utf-8')
    paths['md'].write_text(markdown(report), encoding='utf-8')
    plot(evaluated, paths['png'])
    return report, paths
