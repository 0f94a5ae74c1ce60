# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""What every benchmark writes beside its figures: the machine, the date, the load."""

import json
import os
from pathlib import Path
import platform
import time

RESULTS = Path(__file__).resolve().parent / 'results'


def machine() -> dict:
    model = platform.processor() or platform.machine()
    try:
        with open('/proc/cpuinfo') as cpuinfo:
            model = next(line.split(':', 1)[1].strip() for line in cpuinfo
                         if line.startswith('model name'))
    except (OSError, StopIteration):
        pass
    return {'processor': model, 'cpus': os.cpu_count(), 'platform': platform.platform(),
            'python': platform.python_version()}


def write_results(name: str, result: dict) -> Path:
    """Write ``bench/results/<name>.json`` with machine, date and load average added."""
    result = dict(result, machine=machine(),
                  date=time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
                  load_average_at_end=os.getloadavg())
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f'{name}.json'
    path.write_text(json.dumps(result, indent=2) + '\n')
    print(f'wrote {path}')
    return path
