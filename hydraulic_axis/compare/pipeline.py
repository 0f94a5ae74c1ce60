# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The comparison pipeline: load, sense, extract, compare, write (``compare`` and ``run``)."""

from pathlib import Path

from hydraulic_axis.compare.features import extract, find_opening
from hydraulic_axis.compare.loaders import load_trace
from hydraulic_axis.compare.measurements import is_features_file, load_measurement
from hydraulic_axis.compare.report import compare_features, compare_traces, Comparison, Report
from hydraulic_axis.errors import UserError

#: The presets ``hydraulic-axis run`` puts side by side (the ROS run's own preset from the bag,
#: the others simulated offline): the paper's own simulation and the rig as it was.
REPORT_PRESETS = ('paper_simulation', 'lab_rig')


def report_presets():
    """The presets ``hydraulic-axis run`` shows beside its own (:data:`REPORT_PRESETS`)."""
    return REPORT_PRESETS


def sense(sim_trace, measurement, edge='auto', on_time_s=1.0):
    """``sim_trace`` as the measurement's instruments record it (its ``sensor:`` model).

    The logger's sampling instants are anchored on the applied valve-opening edge (from the
    trace's ``valve`` channel, else from the pressure rise), so the result depends on neither
    where the trace starts nor on reception times.
    """
    t_open = find_opening(sim_trace, edge, on_time_s)[0]
    return measurement.sensor.apply(sim_trace, t_open)


def compare(sim_trace, measurement=None, meas_trace=None, sim_name='', meas_name='',
            preset=''):
    """Compare a loaded simulated Recording with a Measurement (features) or a measured Recording.

    The simulated trace first goes through the measurement's transducer and data-logger model
    (:func:`sense`); the measured one is taken as recorded. A trace whose transducer
    readings p_a_sensor / p_b_sensor were made by the model with the measurement's sensor
    (``Recording.sensor``) is read by the logger as it is, without a second filter.

    Parameters
    ----------
    sim_trace : Recording
    measurement : Measurement, optional
        Features file; with ``meas_trace`` it only supplies the tolerances and conditions
        (default: the shipped gregov2010.yaml).
    meas_trace : Recording, optional
        A measured trace; the features are extracted from it the same way as from the
        simulation (same edge and end-stop methods for both).
    preset : str, optional
        Name of the simulation's preset, for the feature labels (predicted / fitted /
        boundary condition) of the measurement file.
    """
    measurement = measurement or load_measurement()
    cond = measurement.conditions
    on_time = cond['valve_close_s'] - cond['valve_open_s']
    kwargs = dict(valve_open_s=cond['valve_open_s'], on_time_s=on_time)
    if meas_trace is None:
        sim_trace = sense(sim_trace, measurement, on_time_s=on_time)
        notes = list(sim_trace.notes)
        sim_features = extract(sim_trace, **kwargs)
        rows = compare_features(sim_features.values, measurement.features, preset=preset)
        return Report(simulation=sim_name or sim_trace.source,
                      measurement=meas_name or measurement.path, measurement_kind='features',
                      features=rows, traces={}, sim_features=sim_features, sim_trace=sim_trace,
                      measured=measurement, notes=notes,
                      reported_discrepancies=measurement.reported_discrepancies,
                      conditions=cond, preset=preset)
    edge = 'valve' if sim_trace.has('valve') and meas_trace.has('valve') else 'pressure'
    end = 'position' if sim_trace.has('x') and meas_trace.has('x') else 'pressure'
    # the logger's instants on the simulation's applied valve edge, whatever the measured
    # trace has (its pressure rise, interpolated on the output grid, moves with the step)
    sim_trace = sense(sim_trace, measurement, 'auto', on_time)
    notes = list(sim_trace.notes)
    sim_features = extract(sim_trace, edge=edge, end=end, **kwargs)
    meas_features = extract(meas_trace, edge=edge, end=end, **kwargs)
    rows = compare_features(sim_features.values, measurement.features, meas_features.values,
                            preset=preset)
    traces = compare_traces(sim_trace, sim_features.events, meas_trace, meas_features.events,
                            cond.get('duration_s', 3.0))
    notes += meas_trace.notes
    notes.append(f'tolerances: the uncertainties of {measurement.path} (the measured trace '
                 f'carries none)')
    return Report(simulation=sim_name or sim_trace.source,
                  measurement=meas_name or meas_trace.source, measurement_kind='trace',
                  features=rows, traces=traces, sim_features=sim_features,
                  meas_features=meas_features, sim_trace=sim_trace, meas_trace=meas_trace,
                  measured=measurement, notes=notes,
                  reported_discrepancies=measurement.reported_discrepancies, conditions=cond,
                  preset=preset)


def write_outputs(report, out_dir=None, plot=None):
    """Write report.json, report.md and comparison.png into ``out_dir`` (and/or ``plot``).

    Through :class:`hydraulic_axis.outputs.OwnedOutputs`: files compare did not write are
    refused (UserError), its own are replaced only once the new ones are complete.
    """
    from hydraulic_axis.compare.plot import plot_report
    from hydraulic_axis.outputs import OwnedOutputs
    written = []
    if out_dir is not None:
        files = {'report.json': lambda p: Path(p).write_text(report.to_json() + '\n',
                                                             encoding='utf-8'),
                 'report.md': lambda p: Path(p).write_text(report.markdown(), encoding='utf-8')}
        if plot is None:
            files['comparison.png'] = lambda p: plot_report(report, p)
        written += OwnedOutputs(out_dir, 'compare', '--out').write(files)
    if plot is not None:
        plot = Path(plot)
        written += OwnedOutputs(plot.parent, 'compare', '--plot').write(
            {plot.name: lambda p: plot_report(report, p)})
    return written


def compare_paths(sim, measurement=None, out_dir=None, plot=None, bag_signals=None,
                  measurement_signals=None, tolerances=None, preset='',
                  atmospheric_pressure=None, namespace=None,
                  measurement_namespace=None) -> Report:
    """Load, compare and (optionally) write the three files; the whole ``compare`` command.

    Parameters
    ----------
    sim : str or Path
        Bag directory, ``.mcap`` or ``trace.csv`` of the simulation.
    measurement : str or Path, optional
        Features YAML (default: the shipped gregov2010.yaml), a logger CSV or a bag.
    out_dir : str or Path, optional
        Where report.json, report.md and comparison.png go (nothing written without it,
        except ``plot``).
    plot : str or Path, optional
        Path of the PNG (default ``out_dir/comparison.png``).
    bag_signals, measurement_signals : dict, optional
        {channel: 'TOPIC[:FIELD[:UNIT]]'} for the simulated / measured bag.
    tolerances : str or Path, optional
        Features file whose uncertainties are the tolerances against a measured trace.
    preset : str, optional
        Preset of the simulation, for the feature labels of the measurement file.
    atmospheric_pressure : float, optional
        [Pa] subtracted from the absolute FluidPressure readings of a bag (default 101325,
        the plant node's default ``atmospheric_pressure``).
    namespace, measurement_namespace : str, optional
        Namespace of the plant topics in the simulated / measured bag (default: the one
        namespace the bag holds them in; several: UserError listing them).

    Returns
    -------
    Report
        ``report.exit_code`` is 0 when every measured feature is within tolerance, else 1;
        2 when an input is a truncated or unfinished bag (``report.damage`` says what; the
        comparison is of what it holds). Bad input raises UserError (exit status 2 on the
        command line).
    """
    sim_trace = load_trace(sim, bag_signals, atmospheric_pressure, namespace)
    damage = list(sim_trace.damage)
    try:
        if measurement is None or is_features_file(measurement):
            report = compare(sim_trace, load_measurement(measurement), sim_name=str(sim),
                             preset=preset)
        else:
            meas_trace = load_trace(measurement, measurement_signals, atmospheric_pressure,
                                    measurement_namespace, '--measurement-namespace')
            damage += meas_trace.damage
            report = compare(sim_trace, load_measurement(tolerances), meas_trace, str(sim),
                             str(measurement), preset=preset)
    except UserError as exc:
        if not damage:
            raise
        raise UserError(f'{exc}; {"; ".join(damage)}') from None
    report.damage = damage
    report.written = write_outputs(report, out_dir, plot)
    return report


def offline_columns(params_file, measurement=None, presets=None, dt=1e-3):
    """The offline simulations :func:`compare_run` shows beside a ROS run of ``params_file``.

    Each preset (default :func:`report_presets`) with other parameters than ``params_file`` is
    simulated offline (the paper's valve programme, ``conditions.duration_s``, output every
    ``dt`` [s] like the plant node, the measurement's transducer integrated in the model:
    ``sensor.*`` copied from its ``sensor:`` section) and compared with the measurement.
    They do not depend on the run: ``hydraulic-axis run`` computes them while its nodes run.

    Returns
    -------
    list of Report
    """
    from hydraulic_axis.compare.loaders import from_model
    from hydraulic_axis.model import load_params, load_preset, simulate
    from hydraulic_axis.model.valve_program import ValveProgram

    meas = load_measurement(measurement)
    own = Path(params_file).stem
    own_params = meas.sensor.in_model(load_params(params_file, ignore_unknown=True))
    program = ValveProgram()
    duration = float(meas.conditions.get('duration_s', program.end_time + program.pause))
    columns = []
    for preset in report_presets() if presets is None else presets:
        params = meas.sensor.in_model(load_preset(preset))
        if preset == own or params == own_params:
            continue
        trace = from_model(simulate(params, program, duration, dt=dt),
                           source=f'offline simulation of {preset}')
        columns.append(compare(trace, meas, sim_name=f'offline simulation, {dt * 1e3:g} ms '
                               f'samples', preset=preset))
    return columns


def compare_run(bag, params_file, measurement=None, out_dir=None, presets=None, dt=1e-3,
                run_sensor=None, offline=None):
    """The comparison of ``hydraulic-axis run``: the recorded bag beside offline simulations.

    Parameters
    ----------
    bag : str or Path
        The bag of the ROS run.
    params_file : str or Path
        Its parameter file; the stem names the column and picks the labels (``paper_simulation``).
    measurement : str or Path, optional
        Features file (default: the shipped gregov2010.yaml).
    out_dir : str or Path, optional
        Where report.json, report.md and comparison.png go.
    presets, dt
        The offline columns (:func:`offline_columns`).
    run_sensor : dict, optional
        The ``sensor.*`` parameters the ROS run's plant ran with (:attr:`Recording.sensor`
        layout); when they are the measurement's, the bag's pressure_a_sensor /
        pressure_b_sensor readings are used instead of filtering its 1 ms pressures.
    offline : list of Report, optional
        :func:`offline_columns` computed already (same arguments).

    Returns
    -------
    Comparison
        Its verdict (``passed``, ``exit_code``) is the ROS run's.
    """
    meas = load_measurement(measurement)
    own = Path(params_file).stem
    run_trace = load_trace(bag)
    if run_sensor is not None:
        run_trace.sensor = run_sensor
    columns = [compare(run_trace, meas, sim_name=f'{bag} (ROS run, {own})', preset=own)]
    if offline is None:
        offline = offline_columns(params_file, measurement, presets, dt)
    report = Comparison(columns + list(offline))
    report.written = write_outputs(report, out_dir)
    return report
