# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The disk cache of the offline columns of ``hydraulic-axis run`` (real files, real pickles)."""

import shutil

import pytest

from hydraulic_axis import paths
from hydraulic_axis.compare import cache
from hydraulic_axis.compare.cache import cached_offline_columns, offline_key
from hydraulic_axis.compare.measurements import default_path

pytestmark = pytest.mark.quick   # make test-quick (its tests not marked slow), test-compat

PARAMS = paths.config_dir() / 'paper_simulation.yaml'


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv('HYDRAULIC_AXIS_CACHE_DIR', str(tmp_path / 'cache'))
    return tmp_path / 'cache' / 'offline'


def _tables(columns):
    return [column.table() for column in columns]


def test_second_call_is_a_hit_with_the_same_columns(cache_dir):
    first, hit_first = cached_offline_columns(PARAMS)
    second, hit_second = cached_offline_columns(PARAMS)
    assert (hit_first, hit_second) == (False, True)
    assert [c.preset for c in first] == [c.preset for c in second] == ['lab_rig']
    assert _tables(first) == _tables(second)
    assert (first[0].sim_trace['p_a'] == second[0].sim_trace['p_a']).all()
    assert len(list(cache_dir.glob('*.pickle'))) == 1
    again, hit = cached_offline_columns(PARAMS, use=False)   # --no-cache
    assert not hit and _tables(again) == _tables(first)


def test_a_changed_input_is_a_new_key(tmp_path, cache_dir):
    measurement = tmp_path / 'measurement.yaml'
    shutil.copy(default_path(), measurement)
    key = offline_key(PARAMS, measurement, None, 1e-3)
    # the same contents elsewhere: the report names the file, so another key
    assert key != offline_key(PARAMS, None, None, 1e-3)
    cached_offline_columns(PARAMS, measurement)
    measurement.write_text(measurement.read_text() + '\n# edited\n')
    assert offline_key(PARAMS, measurement, None, 1e-3) != key
    assert cached_offline_columns(PARAMS, measurement)[1] is False
    assert offline_key(PARAMS, None, None, 2e-3) != offline_key(PARAMS, None, None, 1e-3)
    assert offline_key(PARAMS, None, ('lab_rig',), 1e-3) != offline_key(
        PARAMS, None, ('lab_rig', 'lab_rig_proportional'), 1e-3)


def test_a_damaged_entry_is_computed_again_and_replaced(cache_dir):
    columns, _ = cached_offline_columns(PARAMS)
    (entry,) = cache_dir.glob('*.pickle')
    entry.write_bytes(b'not a pickle')
    again, hit = cached_offline_columns(PARAMS)
    assert not hit and _tables(again) == _tables(columns)
    assert cached_offline_columns(PARAMS)[1] is True


def test_only_the_most_recent_entries_are_kept(cache_dir, monkeypatch):
    monkeypatch.setattr(cache, 'KEEP', 2)
    for dt in (1e-3, 2e-3, 4e-3):
        cached_offline_columns(PARAMS, presets=('lab_rig',), dt=dt)
    kept = {p.stem for p in cache_dir.glob('*.pickle')}
    assert kept == {offline_key(PARAMS, None, ('lab_rig',), dt) for dt in (2e-3, 4e-3)}


def test_an_unwritable_cache_only_costs_the_saving(tmp_path, monkeypatch):
    blocker = tmp_path / 'file'
    blocker.write_text('')
    monkeypatch.setenv('HYDRAULIC_AXIS_CACHE_DIR', str(blocker))   # a file, not a directory
    columns, hit = cached_offline_columns(PARAMS)
    assert not hit and [c.preset for c in columns] == ['lab_rig']
