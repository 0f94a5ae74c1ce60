# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""`make bench`: run every bench/bench_*.py in turn; each prints its figures and writes
bench/results/<name>.json. This collects them into bench/results/summary.json."""

import json
from pathlib import Path
import platform
import subprocess
import sys
import time

HERE = Path(__file__).resolve().parent


def main() -> int:
    results = HERE / 'results'
    results.mkdir(exist_ok=True)
    scripts = sorted(HERE.glob('bench_*.py'))
    failed = []
    for script in scripts:
        print(f'=== {script.name}', flush=True)
        start = time.monotonic()
        code = subprocess.call([sys.executable, str(script)])
        elapsed = time.monotonic() - start
        print(f'=== {script.name}: exit {code} after {elapsed:.1f} s\n', flush=True)
        if code != 0:
            failed.append(script.name)
    summary = {
        'machine': {'platform': platform.platform(), 'processor': platform.processor(),
                    'cpus': __import__('os').cpu_count(), 'python': platform.python_version()},
        'date': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
        'results': {p.stem: json.loads(p.read_text()) for p in sorted(results.glob('*.json'))
                    if p.stem != 'summary'},
        'failed': failed,
    }
    (results / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    print(f'wrote {results / "summary.json"}')
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
