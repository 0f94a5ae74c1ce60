# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Parameters of the plant node: descriptors, the doc table, and the set-parameter callbacks.

Every model parameter (``PARAM_SPECS``) is a ROS parameter; :data:`NODE_PARAMETERS` adds the
node's own (clock mode, watchdog, frame, lockstep and real-time settings).
"""

import sys

from rcl_interfaces.msg import SetParametersResult

from hydraulic_axis.model import PARAM_SPECS, ParamError, Params
from hydraulic_axis.nodes.plant.constants import CLOCK_MODES, STEP
from hydraulic_axis.ros.conventions import ATMOSPHERIC_PRESSURE
from hydraulic_axis.ros.interface import (JOINT_NAME, JOINT_STATES_FRAME, PRESSURE_A, PRESSURE_B,
                                          PRESSURE_FRAMES, SUPPLY_PRESSURE)
from hydraulic_axis.ros.parameters import descriptor, NodeParam, TYPE_NAMES
from hydraulic_axis.ros.util import priority_param

SPECS = {spec.name: spec for spec in PARAM_SPECS}
# node parameter -> the pressure topic whose header.frame_id it is
PRESSURE_FRAME_PARAMETERS = {'pressure_a_frame_id': PRESSURE_A,
                             'pressure_b_frame_id': PRESSURE_B,
                             'supply_pressure_frame_id': SUPPLY_PRESSURE}

#: the node's own parameters (clock mode, watchdog, frames, lockstep, real-time settings)
NODE_PARAMETERS = (
    NodeParam('clock_mode', str, 'realtime', choices=CLOCK_MODES, read_only=True, description=(
        'realtime: 1 kHz against the wall clock; simulated: the plant owns /clock '
        '(deterministic lockstep with the command publishers)')),
    NodeParam('real_time_factor', float, 0.0, min=0.0, max=1000.0, description=(
        'simulated mode: simulated seconds per wall second, 0 = as fast as possible [-]')),
    NodeParam('step_size', float, STEP, unit='s', min=STEP, max=STEP, read_only=True, description=(
        'model step = publish period, fixed 1 ms (1 kHz) [s]')),
    NodeParam('command_timeout', float, 0.5, unit='s', min=0.0, max=3600.0, description=(
        'watchdog: no valid command for this long -> valve centre (closed); 0 = off [s]')),
    NodeParam('frame_id', str, JOINT_STATES_FRAME, description=(
        'header.frame_id of joint_states')),
    NodeParam('pressure_a_frame_id', str, PRESSURE_FRAMES[PRESSURE_A], description=(
        'header.frame_id of pressure_a: location of the transducer (cylinder port A)')),
    NodeParam('pressure_b_frame_id', str, PRESSURE_FRAMES[PRESSURE_B], description=(
        'header.frame_id of pressure_b: location of the transducer (cylinder port B)')),
    NodeParam('supply_pressure_frame_id', str, PRESSURE_FRAMES[SUPPLY_PRESSURE], description=(
        'header.frame_id of supply_pressure: location of the transducer (pump outlet)')),
    NodeParam('atmospheric_pressure', float, ATMOSPHERIC_PRESSURE,
              unit='Pa', min=0.0, max=2e5, read_only=True, description=(
                  "ambient pressure added to the model's gauge pressures when they are "
                  'published: FluidPressure.fluid_pressure is absolute [Pa]')),
    NodeParam('joint_name', str, JOINT_NAME, read_only=True, description=(
        'JointState joint name of the piston')),
    NodeParam('sync_period', float, 0.02,
              unit='s', min=STEP, max=1.0, read_only=True, description=(
                  'simulated mode: /clock and command lockstep period, a multiple of '
                  'step_size [s]')),
    NodeParam('sync_timeout', float, 5.0, unit='s', min=0.001, max=60.0, description=(
        'simulated mode: wall time to wait for a command publisher at a sync point [s]')),
    NodeParam('sync_min_publishers', int, 1, min=0, max=1000, description=(
        'simulated mode: time does not advance with fewer valve_command publishers [-]')),
    NodeParam('sync_min_subscribers', int, 0, min=0, max=1000, description=(
        'until every output has this many subscribers, simulated time is held at 0; in real '
        'time the plant neither steps nor listens on valve_command (a recorder started '
        'together with the plant misses nothing) [-]')),
    NodeParam('clock_owner', bool, True, read_only=True, description=(
        'simulated mode: publish /clock (true, one plant per domain) or follow the /clock of '
        'another plant in lockstep (false, a further axis in its own namespace)')),
    NodeParam('clock_followers', int, 0, min=0, max=1000, read_only=True, description=(
        'simulated mode, clock owner: hold time at 0 until this many follower plants are '
        'matched [-]')),
    NodeParam('spin_margin', float, 0.0, unit='s', min=0.0, max=1e-3, description=(
        'realtime mode: busy-wait this long before each deadline instead of sleeping (a '
        'core held that long every step; 0: sleep to the deadline) [s]')),
    priority_param('the stepping thread', 'realtime mode'),
    NodeParam('max_catch_up', float, 1.0, unit='s', min=0.0, max=60.0, read_only=True,
              description=(
                  'realtime mode: a lag up to this long is caught up in a burst of steps; a '
                  'longer one is skipped and plant time falls behind the wall clock [s]')),
    NodeParam('stop_after', float, 0.0, unit='s', min=0.0, max=1e9, read_only=True, description=(
        'stop stepping once the step at this plant time (time since the first step) is '
        'published, and exit with status 0 (a batch run); 0 = run until stopped [s]')),
    NodeParam('stats_file', str, '', read_only=True, description=(
        'write the step-loop statistics as JSON to this file at shutdown ("" = none)')),
    NodeParam('axes', list, None, read_only=True, description=(
        'several axes on the power unit of this node (supply.*, fluid.*): their names, each '
        'with its parameters <axis>.* (namespace, joint_name, preset or params_file, model '
        'parameters, controller; doc/ros.md, "Several axes"); empty: one axis, this node\'s')),
    NodeParam('controller', str, '', read_only=True, description=(
        'a controller node composed into this process, fed joint_states and /clock in memory '
        'at every step: position_controller or module:Class ("" or none: none; doc/servo.md)')),
)


#: every parameter of the node, model first: model ``ParamSpec`` and :class:`NodeParam` records
ALL_PARAMETERS = (*PARAM_SPECS, *NODE_PARAMETERS)


def parameter_descriptors():
    """All parameters of the node as ``(name, default, ParameterDescriptor)``, model first."""
    return [(spec.name, spec.default, descriptor(spec)) for spec in ALL_PARAMETERS]


def _range_text(d):
    if d.floating_point_range:
        r = d.floating_point_range[0]
        lo = '' if r.from_value <= -sys.float_info.max else f'{r.from_value:g}'
        hi = '' if r.to_value >= sys.float_info.max else f'{r.to_value:g}'
        return f'{lo} … {hi}'
    if d.integer_range:
        r = d.integer_range[0]
        return f'{r.from_value} … {r.to_value}'
    return d.additional_constraints.replace('one of: ', '')


def parameter_table_markdown() -> str:
    """doc/ros.md's parameter table, generated from the node's ParameterDescriptors."""
    lines = ['| parameter | type | default | range | read-only | description |',
             '| --- | --- | --- | --- | --- | --- |']
    for spec in ALL_PARAMETERS:
        name, default, d = spec.name, spec.default, descriptor(spec)
        shown = f'{default:g}' if isinstance(default, float) else repr(default) \
            if isinstance(default, str) else str(default)
        lines.append(f'| `{name}` | {TYPE_NAMES[spec.type]} | {shown} | {_range_text(d)} '
                     f'| {"yes" if d.read_only else ""} | {d.description.replace("|", "/")} |')
    return '\n'.join(lines)


class ParameterCallbacks:
    """Mixin of :class:`~hydraulic_axis.nodes.plant.node.PlantNode`: parameter changes at run time.

    Model parameters are validated by the model (``Params.from_flat``) and handed to the step
    loop (``_pending_params``, applied between two steps); node parameters take effect at once.
    """

    def _model_changes(self, parameters):
        """The model parameters among ``parameters``: {target: {name: value}}, target -1 for
        the node's own (with axes: the power unit's), i for axis i's ``<axis>.<name>``."""
        from hydraulic_axis.nodes.plant.axes import AXIS_MODEL_NAMES

        out = {}
        for p in parameters:
            if p.name in SPECS:
                out.setdefault(-1, {})[p.name] = p.value
                continue
            axis, _, name = p.name.partition('.')
            index = self._axis_index.get(axis)
            if index is not None and name in AXIS_MODEL_NAMES:
                out.setdefault(index, {})[name] = p.value
        return out

    def _validate_parameters(self, parameters):
        """Refuse a parameter set the model would reject (with the model's reason)."""
        if self._declaring:
            return SetParametersResult(successful=True)
        from hydraulic_axis.nodes.plant.axes import PER_AXIS, unit_change

        for target, changes in self._model_changes(parameters).items():
            try:
                if target < 0:
                    if self.several:
                        for name in changes:
                            reason = unit_change(name)
                            if reason is not None:
                                return SetParametersResult(successful=False, reason=reason)
                    Params.from_flat({**self._flat, **changes})
                else:
                    params = Params.from_flat({**self._axis_flat[target], **changes})
                    self.model.check_params(target, params)   # e.g. one line step per pump
            except ParamError as exc:
                where = f'{self.axes[target].name}.' if target >= 0 else ''
                return SetParametersResult(successful=False, reason=f'{where}{exc}')
        if self.several:
            for p in parameters:
                if p.name in PER_AXIS:
                    return SetParametersResult(successful=False, reason=(
                        f'{p.name}: with axes, every axis has its own (<axis>.{p.name})'))
        return SetParametersResult(successful=True)

    def _apply_parameters(self, parameters):
        if self._declaring:
            return
        for target, changes in self._model_changes(parameters).items():
            # a new dict, whole: the step loop takes the one it finds (_between_steps)
            pending = dict(self._pending_params)
            if target < 0:
                self._flat.update(changes)
                params = Params.from_flat(self._flat)
                pending['supply'] = params
                if not self.several:   # the one axis's parameters are the node's, its unit's too
                    self._axis_flat[0] = dict(self._flat)
                    pending[0] = params
                where = ''
            else:
                self._axis_flat[target].update(changes)
                pending[target] = Params.from_flat(self._axis_flat[target])
                where = f'{self.axes[target].name}.'
            self._pending_params = pending
            self._dirty = True
            self.get_logger().info('parameters changed (effective at the next step): ' +
                                   ', '.join(f'{where}{k}={v!r}' for k, v in changes.items()))
        for p in parameters:
            if p.name == 'real_time_factor':
                self._rtf = p.value
                self._rebase = True
            elif p.name == 'command_timeout':
                self._timeout_ns = int(p.value * 1e9)
            elif p.name == 'frame_id':
                self.axes[0]._frame_id = p.value
                self._frames_changed = True
                self._dirty = True
            elif p.name in PRESSURE_FRAME_PARAMETERS:
                self._pressure_frames[PRESSURE_FRAME_PARAMETERS[p.name]] = p.value
                self._frames_changed = True
                self._dirty = True
            elif p.name == 'sync_timeout':
                self._sync_timeout = p.value
            elif p.name == 'sync_min_publishers':
                self._sync_min = p.value
            elif p.name == 'sync_min_subscribers':
                self._sync_min_subs = p.value
            elif p.name == 'spin_margin':
                self._spin_margin_ns = int(p.value * 1e9)
