# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""One step from release: ``bloom-generate rosdebian --ros-distro jazzy --os-name ubuntu
--os-version noble`` (bloom from PyPI) on a fresh clone of HEAD, rosdep/hydraulic_axis.yaml in
the sources as README.md adds it, writes debian/. What still blocks a binary release is the pip
keys: they come out as Debian names that do not exist (doc/release.md#bloom); this test pins that
list, so a key that gains a Debian package, or a new pip key, shows here."""

from pathlib import Path
import re
import subprocess

import pytest
import yaml

from release_tools import rosdep_env, Unavailable

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_bloom_generate_rosdebian_for_noble(tmp_path):
    src = tmp_path / 'hydraulic_axis'
    out = subprocess.run(['git', 'clone', '--quiet', str(ROOT), str(src)], capture_output=True,
                         text=True)
    if out.returncode != 0:
        pytest.skip(f'not a git checkout: {out.stderr.strip()}')
    rules = src / 'rosdep' / 'hydraulic_axis.yaml'
    try:
        env = rosdep_env(tmp_path / 'rosdep', [rules])
    except Unavailable as exc:
        pytest.skip(str(exc))
    bloom = subprocess.run(['bloom-generate', 'rosdebian', '--ros-distro', 'jazzy',
                            '--os-name', 'ubuntu', '--os-version', 'noble'], cwd=src, env=env,
                           capture_output=True, text=True, timeout=300)
    log = bloom.stdout + bloom.stderr
    assert bloom.returncode == 0, log
    control = (src / 'debian' / 'control').read_text(encoding='utf-8')
    assert 'Source: ros-jazzy-hydraulic-axis' in control
    changelog = (src / 'debian' / 'changelog').read_text(encoding='utf-8')
    assert changelog.startswith('ros-jazzy-hydraulic-axis (0.1.0-0noble) noble'), changelog[:80]
    assert 'First release' in changelog   # from CHANGELOG.rst
    depends = re.search(r'^Depends: (.*)$', control, re.M).group(1).split(', ')
    build = re.search(r'^Build-Depends: (.*)$', control, re.M).group(1).split(', ')
    pip_names = {name for rule in yaml.safe_load(rules.read_text()).values()
                 for name in rule['ubuntu']['pip']['packages']}
    # Debian names are python3-*, ros-jazzy-* or debhelper's; the rest are pip's
    foreign = sorted(d.split()[0] for d in depends + build
                     if not re.match(r'(python3-|ros-jazzy-|debhelper|dh-python|\$\{)', d))
    assert foreign == sorted(pip_names | {'mcap-ros2-support'}), foreign
