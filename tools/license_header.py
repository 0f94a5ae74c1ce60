# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The licence header of every Python file: check it, or add it where it is missing.

Every tracked ``*.py`` file opens with the two lines of HEADER (after a ``#!`` line, if any),
the project's equivalent of ament_copyright, which has no PyPI release: an SPDX identifier that
matches package.xml's licence and the LICENSE file, and the copyright line. The check is
test/test_package_hygiene.py; ``python tools/license_header.py --fix`` adds the header to the
files that lack it (for a merge that brought new files), ``python tools/license_header.py``
lists them and exits 1 if there are any.
"""

import argparse
from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent
HEADER = ('# SPDX-License-Identifier: Apache-2.0\n'
          '# Copyright 2026 hydraulic_axis maintainers\n')


def python_files(root=ROOT):
    """The tracked Python files (git ls-files), as paths under ``root``."""
    out = subprocess.run(['git', 'ls-files', '*.py'], cwd=root, capture_output=True, text=True,
                         check=True)
    return [root / line for line in out.stdout.splitlines() if line]


def has_header(text):
    """Whether ``text`` opens with HEADER (after a ``#!`` line)."""
    if text.startswith('#!'):
        text = text.split('\n', 1)[1] if '\n' in text else ''
    return text.startswith(HEADER)


def add_header(text):
    """``text`` with HEADER put in, after a ``#!`` line if there is one."""
    if text.startswith('#!'):
        first, _, rest = text.partition('\n')
        return first + '\n' + HEADER + rest
    return HEADER + text


def missing(root=ROOT):
    """The tracked Python files without the header, relative to ``root``."""
    return [p.relative_to(root) for p in python_files(root)
            if not has_header(p.read_text(encoding='utf-8'))]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--fix', action='store_true', help='add the header where it is missing')
    args = parser.parse_args(argv)
    lacking = missing()
    if args.fix:
        for rel in lacking:
            path = ROOT / rel
            path.write_text(add_header(path.read_text(encoding='utf-8')), encoding='utf-8')
        print(f'license_header: added the header to {len(lacking)} file(s)')
        return 0
    for rel in lacking:
        print(f'{rel}: no licence header (python tools/license_header.py --fix adds it)')
    return 1 if lacking else 0


if __name__ == '__main__':
    sys.exit(main())
