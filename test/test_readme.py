"""The README's generated parts are current, and its first lines are the two commands."""

from pathlib import Path
import re

from hydraulic_axis.plant_node import parameter_table_markdown

README = Path(__file__).resolve().parent.parent / 'README.md'


def block(text, name):
    match = re.search(rf'<!-- {name}:begin -->\n(.*?)<!-- {name}:end -->', text, re.S)
    assert match, f'README.md has no {name} block'
    return match.group(1).strip()


def test_parameter_table_matches_the_descriptors():
    assert block(README.read_text(), 'parameter-table') == parameter_table_markdown().strip(), (
        'README parameter table is stale: paste hydraulic_axis.plant_node.'
        'parameter_table_markdown() between the parameter-table markers')


def test_first_lines_are_make_run_and_make_test():
    head = README.read_text().splitlines()[:6]
    assert any(line.startswith('make run') for line in head)
    assert any(line.startswith('make test') for line in head)
