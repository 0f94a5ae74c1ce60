#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Soak check of the test suite: ``make test`` on fresh clones, N times in a row, plus loaded runs.

Each run clones the repository (the committed state of ``--ref``, default HEAD) into a new
temporary directory and runs the README's test command there, venv creation and numba's cold
compile included, exactly as CI does. ``--load K`` adds K more runs while a competing process
keeps one core busy (a Python busy loop, started and ended by this script by its PID). Every
failed or erroring test is reported with its test id; the summary goes to stdout and to
``soak/<UTC time>/summary.json`` beside each run's full output and JUnit report
(``run<k>.log``; ``run<k>-shared.xml`` and ``run<k>-exclusive.xml``, the JUnit reports of
``make test``'s two phases).

    python3 tools/soak.py -n 3 --load 1        # or: make soak SOAK_ARGS='-n 3 --load 1'

Exit status 0 when every run passed, 1 when some test failed in some run, 2 on bad arguments.
Not part of ``make test``: a round of four runs took 22 minutes on 2 cores (2026-12-24).
"""

import argparse
import datetime
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ElementTree

ROOT = Path(__file__).resolve().parents[1]
BUSY_LOOP = 'while True:\n    pass\n'


def failures(junit_xml):
    """(passed, failed, skipped, [(test id, kind, first line of the message)]) from a report."""
    if not junit_xml.exists():
        return 0, 0, 0, []
    tree = ElementTree.parse(junit_xml)
    found, passed, skipped = [], 0, 0
    for case in tree.iter('testcase'):
        path = case.get('classname', '').replace('.', '/')
        test_id = f'{path}.py::{case.get("name")}'
        bad = [child for child in case if child.tag in ('failure', 'error')]
        if any(child.tag == 'skipped' for child in case):
            skipped += 1
        elif bad:
            for child in bad:
                message = (child.get('message') or child.text or '').strip().splitlines()
                found.append((test_id, child.tag, message[0][:200] if message else ''))
        else:
            passed += 1
    return passed, len({t for t, _, _ in found}), skipped, found


def one_run(index, ref, out_dir, loaded, keep):
    """Clone ``ref`` and run ``make test`` there; the run's record (a dict)."""
    workdir = Path(tempfile.mkdtemp(prefix=f'soak{index}-'))
    clone = workdir / 'hydraulic_axis'
    log_path = out_dir / f'run{index}.log'
    junit = out_dir / f'run{index}'     # make test writes run<k>-shared.xml, run<k>-exclusive.xml
    busy = None
    started = time.monotonic()
    try:
        subprocess.run(['git', 'clone', '--quiet', str(ROOT), str(clone)], check=True)
        subprocess.run(['git', '-C', str(clone), 'checkout', '--quiet', ref], check=True)
        env = dict(os.environ)
        env['JUNIT'] = str(junit)
        if loaded:
            busy = subprocess.Popen([sys.executable, '-c', BUSY_LOOP])
        load_before = os.getloadavg()[0]
        with open(log_path, 'w') as log:
            status = subprocess.run(['make', 'test'], cwd=clone, env=env, stdout=log,
                                    stderr=subprocess.STDOUT).returncode
        load_after = os.getloadavg()
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()
        if not keep:
            shutil.rmtree(workdir, ignore_errors=True)
    passed = failed = skipped = 0
    found = []
    for phase in ('shared', 'exclusive'):
        counts = failures(out_dir / f'run{index}-{phase}.xml')
        passed, failed, skipped = passed + counts[0], failed + counts[1], skipped + counts[2]
        found += counts[3]
    return {'run': index, 'ref': ref, 'competing_core_busy': loaded, 'status': status,
            'seconds': round(time.monotonic() - started, 1), 'passed': passed,
            'failed': failed, 'skipped': skipped, 'failures': found,
            'load_average_at_start': round(load_before, 2),
            'load_average_1_5_15_at_end': [round(x, 2) for x in load_after],
            'log': str(log_path), 'clone': str(clone) if keep else None}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('-n', '--runs', type=int, default=3, help='quiet runs (default 3)')
    parser.add_argument('--load', type=int, default=1,
                        help='more runs with one core kept busy (default 1)')
    parser.add_argument('--ref', default='HEAD', help='commit to test (default HEAD)')
    parser.add_argument('--keep', action='store_true', help='keep the clones')
    args = parser.parse_args(argv)
    if args.runs < 0 or args.load < 0 or args.runs + args.load == 0:
        parser.error('-n and --load: counts >= 0, at least one run')
    ref = subprocess.run(['git', '-C', str(ROOT), 'rev-parse', args.ref], check=True,
                         capture_output=True, text=True).stdout.strip()
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    out_dir = ROOT / 'soak' / stamp
    out_dir.mkdir(parents=True)
    records = []
    plan = [False] * args.runs + [True] * args.load
    for index, loaded in enumerate(plan, start=1):
        print(f'run {index}/{len(plan)} of {ref[:10]}'
              + (' with one core kept busy' if loaded else '') + ' ...', flush=True)
        record = one_run(index, ref, out_dir, loaded, args.keep)
        records.append(record)
        print(f'  status {record["status"]}: {record["passed"]} passed, {record["failed"]} '
              f'failed, {record["skipped"]} skipped in {record["seconds"]:.0f} s '
              f'(load {record["load_average_at_start"]} at start, '
              f'{record["load_average_1_5_15_at_end"]} at end)', flush=True)
        for test_id, kind, message in record['failures']:
            print(f'  {kind.upper()} {test_id}: {message}', flush=True)
        (out_dir / 'summary.json').write_text(json.dumps(records, indent=2) + '\n')
    bad = [r for r in records if r['status'] != 0]
    print(f'{len(records) - len(bad)} of {len(records)} runs passed; summary in '
          f'{out_dir / "summary.json"}')
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main())
