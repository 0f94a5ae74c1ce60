# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The README is short and starts with the two commands; generated blocks are current where they
live; every relative link of the README and the doc pages reaches a file and, if named, a heading.
"""

from pathlib import Path
import re

import pytest

from hydraulic_axis.nodes.plant import parameter_table_markdown

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / 'README.md'
PAGES = [README, ROOT / 'bench' / 'README.md', *sorted((ROOT / 'doc').glob('*.md'))]
LINK = re.compile(r'\]\(([^)\s]+)\)')


def block(path, name):
    match = re.search(rf'<!-- {name}:begin -->\n(.*?)<!-- {name}:end -->', path.read_text(), re.S)
    assert match, f'{path.name} has no {name} block'
    return match.group(1).strip()


def anchors(path):
    """GitHub's heading anchors of a markdown file (lower case, punctuation dropped, - for ' ')."""
    text = re.sub(r'```.*?```', '', path.read_text(), flags=re.S)
    found = set()
    for heading in re.findall(r'^#+ (.*)$', text, re.M):
        slug = re.sub(r'[^\w\- ]', '', heading.strip().lower()).replace(' ', '-')
        found.add(slug)
    return found


def test_parameter_table_matches_the_descriptors():
    page = ROOT / 'doc' / 'ros.md'
    assert block(page, 'parameter-table') == parameter_table_markdown().strip(), (
        'doc/ros.md parameter table is stale: paste hydraulic_axis.nodes.plant.'
        'parameter_table_markdown() between the parameter-table markers')


def test_first_lines_are_make_run_and_make_test():
    head = README.read_text().splitlines()[:6]
    assert any(line.startswith('make run') for line in head)
    assert any(line.startswith('make test') for line in head)


def test_readme_is_at_most_250_lines():
    assert len(README.read_text().splitlines()) <= 250


def test_every_relative_link_reaches_a_file_and_heading():
    broken = []
    for page in PAGES:
        for target in LINK.findall(page.read_text()):
            if re.match(r'[a-z]+:', target):
                continue   # http(s), mailto
            path, _, anchor = target.partition('#')
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                broken.append(f'{page.relative_to(ROOT)}: {target} (no such file)')
            elif anchor and dest.suffix == '.md' and anchor not in anchors(dest):
                broken.append(f'{page.relative_to(ROOT)}: {target} (no such heading)')
    assert not broken, '\n'.join(broken)
