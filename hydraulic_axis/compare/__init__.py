# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Compare a simulated trace or bag with measurement data (features file, logger CSV or bag).

Python entry point (``hydraulic-axis run`` uses it)::

    from hydraulic_axis.compare import compare_paths
    report = compare_paths('runs/latest/bag', out_dir='runs/latest')
    print(report.table()); sys.exit(report.exit_code)
"""

from hydraulic_axis.compare.features import extract, FEATURES
from hydraulic_axis.compare.loaders import load_trace
from hydraulic_axis.compare.measurements import load_measurement, Measurement
from hydraulic_axis.compare.pipeline import (compare, compare_paths, compare_run, offline_columns,
                                             REPORT_PRESETS, report_presets, sense,
                                             write_outputs)
from hydraulic_axis.compare.recording import Recording
from hydraulic_axis.compare.report import Comparison, Report

__all__ = ['compare_paths', 'compare', 'compare_run', 'sense', 'extract', 'load_trace',
           'load_measurement', 'Report', 'Comparison', 'Recording', 'Measurement', 'FEATURES',
           'write_outputs', 'REPORT_PRESETS', 'report_presets', 'offline_columns']
