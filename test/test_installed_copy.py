# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Under ``colcon test`` (the package installed in an ament prefix on AMENT_PREFIX_PATH) the tests
import that installed copy and start its executables, not the source tree's or a venv's."""

from pathlib import Path

from conftest import installed_site_packages
import pytest

import hydraulic_axis
from hydraulic_axis.ros.processes import executable


def test_the_tests_use_the_installed_copy_under_colcon():
    site = installed_site_packages()
    if site is None:
        pytest.skip('hydraulic_axis is not installed in an ament prefix on AMENT_PREFIX_PATH '
                    '(this is not a colcon test run)')
    assert Path(hydraulic_axis.__file__).resolve().is_relative_to(site.resolve()), (
        hydraulic_axis.__file__, site)
    prefix = site.parents[2] if site.parent.parent.name == 'lib' else site.parents[3]
    for name in ('hydraulic-axis', 'plant_node', 'recorder_node'):
        assert Path(executable(name)) == prefix / 'lib' / 'hydraulic_axis' / name
