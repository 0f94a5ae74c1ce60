# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""What an ament_python package carries beside its code: LICENSE, package.xml in format 3
(parsed and validated by catkin_pkg, as colcon, rosdep and bloom read it), CHANGELOG.rst in
catkin's format, a licence header in every Python file (tools/license_header.py, the project's
equivalent of ament_copyright, which has no PyPI release)."""

import hashlib
from pathlib import Path
import re
import subprocess
import sys

from catkin_pkg.changelog import get_changelog_from_path
from catkin_pkg.package import InvalidPackage, parse_package
import pytest

ROOT = Path(__file__).resolve().parent.parent
# sha256 of the Apache License 2.0 text as apache.org publishes it (LICENSE-2.0.txt, 202 lines)
APACHE_2_0_SHA256 = 'cfc7749b96f63bd31c3c42b5c471bf756814053e847c10f3eb003417bc523d30'
sys.path.insert(0, str(ROOT / 'tools'))
import license_header  # noqa: E402

pytestmark = pytest.mark.compat   # make test-compat (with the quick modules)


def test_license_is_the_apache_2_0_text():
    text = (ROOT / 'LICENSE').read_bytes()
    assert hashlib.sha256(text).hexdigest() == APACHE_2_0_SHA256
    assert text.decode().splitlines()[1].strip() == 'Apache License'


def test_package_xml_is_valid_format_3():
    warnings = []
    package = parse_package(ROOT / 'package.xml', warnings=warnings)
    assert package.package_format == 3
    assert not warnings, warnings
    package.validate()   # raises InvalidPackage (name, version, maintainers, licences, deps)
    assert package.name == 'hydraulic_axis'
    assert [str(lic) for lic in package.licenses] == ['Apache-2.0']
    assert package.get_build_type() == 'ament_python'
    setup = (ROOT / 'setup.py').read_text(encoding='utf-8')
    assert f"version='{package.version}'" in setup, 'setup.py and package.xml versions differ'
    assert "license='Apache-2.0'" in setup


def test_the_package_xml_check_can_fail(tmp_path):
    """A format-3 package.xml with an unknown tag and a bad version is refused."""
    bad = (ROOT / 'package.xml').read_text(encoding='utf-8')
    bad = bad.replace('<version>', '<version>0.1.x</version><versoin>', 1)
    bad = bad.replace('</version>', '</versoin>', 1)
    (tmp_path / 'package.xml').write_text(bad, encoding='utf-8')
    with pytest.raises(InvalidPackage):
        parse_package(tmp_path / 'package.xml').validate()


def test_changelog_is_in_catkin_format_with_this_version():
    path = ROOT / 'CHANGELOG.rst'
    text = path.read_text(encoding='utf-8')
    title = 'Changelog for package hydraulic_axis'
    assert text.startswith(f"{'^' * len(title)}\n{title}\n{'^' * len(title)}\n"), text[:120]
    changelog = get_changelog_from_path(str(path), 'hydraulic_axis')
    versions = [version for version, _, _ in changelog.foreach_version()]
    package = parse_package(ROOT / 'package.xml')
    assert versions and versions[0] == package.version, versions
    for version, date, content in changelog.foreach_version():
        assert date is not None, f'{version}: no date in its heading'
        heading = f'{version} ({date:%Y-%m-%d})'
        assert re.search(rf'^{re.escape(heading)}\n-{{{len(heading)}}}\n', text, re.M), heading
        assert str(content).strip(), f'{version}: no entries'
    # catkin's own check of the file (what catkin_prepare_release runs)
    out = subprocess.run([sys.executable, '-c', 'from catkin_pkg.cli.test_changelog import '
                          'main; main()'], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_every_python_file_has_the_licence_header():
    lacking = license_header.missing(ROOT)
    assert not lacking, (f'{len(lacking)} file(s) without the licence header '
                         f'(python tools/license_header.py --fix): {[str(p) for p in lacking]}')


def test_the_header_check_can_fail():
    assert license_header.has_header(license_header.HEADER + '"""Doc."""\n')
    assert license_header.has_header('#!/usr/bin/env python3\n' + license_header.HEADER)
    assert not license_header.has_header('"""Doc."""\n' + license_header.HEADER)
    assert not license_header.has_header('# SPDX-License-Identifier: MIT\n')
    fixed = license_header.add_header('#!/usr/bin/env python3\nprint(1)\n')
    assert fixed.startswith('#!/usr/bin/env python3\n# SPDX') and license_header.has_header(fixed)
