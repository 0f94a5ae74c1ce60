# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""An axes file (``hydraulic-axis simulate --axes``) as the nodes of ``axes.launch.py``.

One file describes the rig for the offline run and for the launch: :func:`axes_plan` reads it
(:func:`hydraulic_axis.model.multi_axis.load_axes`, every mistake one line naming the file and
entry) and gives the plant's parameters (``axes``, each axis's ``<axis>.preset`` or
``<axis>.params_file`` and its ``set`` as ``<axis>.<name>``; the supply's preset or params file
and its ``set`` as the node's own) and one valve program per axis. Imports no launch module.
"""

from pathlib import Path
from typing import NamedTuple, Optional

from hydraulic_axis.model.multi_axis import load_axes
from hydraulic_axis.model.param_specs import ParamError
from hydraulic_axis.ros.launch_checks import LaunchArgumentError
from hydraulic_axis.yamlutil import safe_load

#: the valve program of an axis without one: closed for the whole run
CLOSED = {'start_delay': 3600.0, 'on_time': 1.0, 'repetitions': 1}
#: sync periods the simulated clock may take, coarsest first (the plant's default: 0.02 s)
SYNC_PERIODS = (0.1, 0.05, 0.02)


def sync_period(programs) -> float:
    """The coarsest of :data:`SYNC_PERIODS` on whose grid every edge of ``programs`` lies
    (ValvePrograms; None: closed), so that the lockstep applies every edge at its instant, as
    with 1 ms; 0.02 s (the plant's default) with a ramp, which no grid holds exactly.

    Every ``/clock`` costs the plant a shared-memory push to each valve node's readers (16 %
    of its stepping thread with four axes at 0.02 s; doc/ros.md): the coarser, the faster.
    """
    programs = [program for program in programs if program is not None]
    if not any(program.ramp_time for program in programs):
        edges = [t for program in programs for t, _ in program.edges()]
        for period in SYNC_PERIODS[:-1]:
            if all(abs(t / period - round(t / period)) < 1e-9 for t in edges):
                return period
    return SYNC_PERIODS[-1]


class AxesPlan(NamedTuple):
    """What axes.launch.py starts: the plant's parameter files and values, the valve node
    parameters of every axis (in the axes' order), and the index of the axis whose program
    ends last (its valve node ends the run)."""

    plant_files: list
    plant_values: dict
    valves: list          # (axis name, valve_command_node parameters)
    last: int
    end: float            # [s] the end of the last program


class AxesFileError(LaunchArgumentError):
    """An axes file the launch cannot run (one line; ros2 launch exits with status 1)."""


def _section(path, entry):
    """(parameter file or None, set values) of a supply or axis entry of the axes file."""
    changes = {str(k): v for k, v in (entry.get('set') or {}).items()}
    if 'params' in entry:
        return str((Path(path).parent / str(entry['params'])).resolve()), changes
    return None, changes


def axes_plan(path, config, hold_time=0.5) -> AxesPlan:
    """The plan of the axes file ``path`` (``config``: the package's config directory)."""
    try:
        supply, axes = load_axes(path)
    except ParamError as exc:
        raise AxesFileError(str(exc)) from None
    data = safe_load(Path(path).read_text())
    entries = data['axes']
    unit = data.get('supply') or entries[0]
    unit_file, unit_set = _section(path, unit)
    files = [unit_file or str(Path(config) / f'{unit["preset"]}.yaml')]
    values = dict(unit_set)
    values['axes'] = [axis.name for axis in axes]
    values['sync_period'] = sync_period([axis.program for axis in axes])
    ends = []
    valves = []
    for axis, entry in zip(axes, entries):
        params_file, changes = _section(path, entry)
        if params_file:
            values[f'{axis.name}.params_file'] = params_file
        else:
            values[f'{axis.name}.preset'] = str(entry['preset'])
        for name, value in changes.items():
            if not name.startswith('supply.'):   # the unit's, not an axis's
                values[f'{axis.name}.{name}'] = value
        program = axis.program
        if program is None:
            valves.append((axis.name, dict(CLOSED)))
            ends.append(None)
            continue
        valves.append((axis.name, {name: getattr(program, name) for name in (
            'start_delay', 'on_time', 'pause', 'repetitions', 'amplitude', 'direction',
            'ramp_time')}))
        ends.append(program.end_time)
    known = [end for end in ends if end is not None]
    if not known:
        raise AxesFileError(f'{path}: no axis has a program (the launch runs until the last '
                            f'program has ended)')
    end = max(known)
    last = ends.index(end)
    valves[last][1]['hold_time'] = hold_time
    return AxesPlan(files, values, valves, last, end)


def launch_file_check(path: Optional[str]) -> str:
    """The axes file argument as an absolute path, or AxesFileError (one line)."""
    if not path:
        raise AxesFileError('axes_file:=: an empty path')
    resolved = Path(path).expanduser().resolve()
    if not resolved.is_file():
        raise AxesFileError(f'axes_file:={path}: no such file ({resolved})')
    return str(resolved)


def params_file(plant, recorder) -> str:
    """A ROS params file (JSON, which is YAML) with the sections ``/**/plant`` and
    ``/**/recorder`` of ``plant_with_recorder``; its path. Dotted names are nested, as the
    node declares them (``axis_1.preset`` -> ``axis_1: {preset: ...}``)."""
    import json
    import tempfile

    def nested(flat):
        tree = {}
        for name, value in flat.items():
            *path, leaf = name.split('.')
            node = tree
            for part in path:
                node = node.setdefault(part, {})
            node[leaf] = value
        return tree

    data = {'/**/plant': {'ros__parameters': nested(plant)},
            '/**/recorder': {'ros__parameters': nested(recorder)}}
    fd, path = tempfile.mkstemp(prefix='hydraulic_axis_axes_', suffix='.yaml')
    with open(fd, 'w', encoding='utf-8') as f:
        json.dump(data, f, indent=1)
    return path
