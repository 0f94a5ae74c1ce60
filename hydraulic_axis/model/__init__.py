# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Valve + differential cylinder model of Gregov & Siminiati (2010); physics only, no ROS.

``Params`` (validated, frozen) -> ``Plant`` (1 ms steps, compiled RK4 substeps, lumped or
transmission lines; the spool from ``valve``) or ``simulate`` (compiled offline loop) ->
``Sample`` / ``Trace``; ``MultiAxisPlant`` (``multi_axis``) steps several axes on one power
unit; ``reference`` holds the stiff solve_ivp checks (lumped lines).
"""

from hydraulic_axis.model.param_specs import PARAM_SPECS, ParamError, ParamSpec
from hydraulic_axis.model.params import (DEFAULT_PRESET, list_presets, load_params, load_preset,
                                         Params)

#: imported on first use: loading parameters needs no compiled kernel (numba: ~0.3 s import)
_PLANT_NAMES = ('Plant', 'Sample', 'simulate', 'Trace')


def __getattr__(name):
    if name in _PLANT_NAMES:
        from hydraulic_axis.model import plant
        return getattr(plant, name)
    if name == 'MultiAxisPlant':
        from hydraulic_axis.model import multi_axis
        return multi_axis.MultiAxisPlant
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['ParamSpec', 'PARAM_SPECS', 'Params', 'ParamError', 'load_params', 'load_preset',
           'list_presets', 'DEFAULT_PRESET', 'Plant', 'Sample', 'simulate', 'Trace',
           'MultiAxisPlant']
