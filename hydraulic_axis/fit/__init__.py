# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Parameter identification (``hydraulic-axis fit``) and studies (``hydraulic-axis sweep``).

``problem`` (free parameters, experiments) -> ``objective`` (weighted residuals of one model
run) -> ``solve`` (trf / multistart / differential evolution on the ``engine``: Dask
distributed) -> ``stats`` (intervals, identifiability) -> ``report`` (params file, report.md,
report.json, residuals.png). ``sweep`` runs designs (grid, lhs, mc, oat, sobol) on the same
engine. The physics is ``hydraulic_axis.model``'s; nothing here imports ROS.
"""
