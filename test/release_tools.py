# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ROS release tools (rosdep, bloom) from PyPI and the rosdistro snapshot, for the tests.

rosdep and bloom are a maintainer's tools, not dependencies of the package: they go into a venv
of their own, pinned by requirements-release.txt, made once per version of that file and kept in
the user's cache directory (``~/.cache/hydraulic_axis/release-tools-HASH``), so that a rerun or a
fresh clone on the same machine finds it at once. ``python test/release_tools.py`` (``make
release-tools``) makes it and prints its ``bin`` directory.

The rosdep database is the snapshot of the public rosdistro repository in
``../shared/rosdistro`` beside the checkout (its README.md), with this package's own rule file
``rosdep/hydraulic_axis.yaml`` added to the sources list as a user adds it.
"""

import fcntl
import hashlib
import os
from pathlib import Path
import shlex
import shutil
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent
REQUIREMENTS = ROOT / 'requirements-release.txt'
# pip's words when the registry cannot be reached at all (then the tests skip, saying so)
UNREACHABLE = ('Failed to establish a new connection', 'Temporary failure in name resolution',
               'Network is unreachable', 'No route to host', 'Connection refused',
               'Could not fetch URL', 'connection timed out', 'Read timed out')


class Unavailable(Exception):
    """The tools or the snapshot cannot be had here (the message says why)."""


def venv_dir():
    """Where the tools' venv of this requirements-release.txt and this Python lives."""
    digest = hashlib.sha256(REQUIREMENTS.read_bytes()
                            + sys.version.encode()).hexdigest()[:12]
    cache = Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache')
    return cache / 'hydraulic_axis' / f'release-tools-{digest}'


def tools_bin():
    """The ``bin`` directory of the tools' venv (rosdep, bloom-generate), made when missing.

    Raises :class:`Unavailable` when PyPI cannot be reached; any other failure of pip is an
    error (its output in the message).
    """
    venv = venv_dir()
    stamp = venv / '.installed'
    if stamp.is_file():
        return venv / 'bin'
    venv.parent.mkdir(parents=True, exist_ok=True)
    with open(venv.parent / f'{venv.name}.lock', 'w') as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)   # parallel test workers: one builds, the others wait
        if stamp.is_file():
            return venv / 'bin'
        shutil.rmtree(venv, ignore_errors=True)
        subprocess.run([sys.executable, '-m', 'venv', str(venv)], check=True,
                       capture_output=True)
        pip = subprocess.run([str(venv / 'bin' / 'python'), '-m', 'pip', 'install', '--quiet',
                              '--disable-pip-version-check', '-r', str(REQUIREMENTS)],
                             capture_output=True, text=True, timeout=900)
        if pip.returncode != 0:
            shutil.rmtree(venv, ignore_errors=True)
            text = pip.stdout + pip.stderr
            if any(word.lower() in text.lower() for word in UNREACHABLE):
                raise Unavailable(f'PyPI unreachable: cannot install {REQUIREMENTS.name} '
                                  f'({text.strip().splitlines()[-1]})')
            raise RuntimeError(f'pip install -r {REQUIREMENTS.name} failed:\n{text}')
        stamp.write_text('')
    return venv / 'bin'


def rosdistro_snapshot():
    """The rosdistro snapshot directory: ../shared/rosdistro beside the checkout, else
    /work/shared/rosdistro, else $HYDRAULIC_AXIS_ROSDISTRO."""
    for candidate in (os.environ.get('HYDRAULIC_AXIS_ROSDISTRO'),
                      ROOT.parent / 'shared' / 'rosdistro', '/work/shared/rosdistro'):
        if candidate and (Path(candidate) / 'setup.sh').is_file():
            return Path(candidate)
    raise Unavailable('no rosdistro snapshot (../shared/rosdistro beside the checkout, or set '
                      'HYDRAULIC_AXIS_ROSDISTRO)')


def rosdep_env(scratch, extra_sources=()):
    """The environment for rosdep (and bloom) against the snapshot, sources in ``scratch``.

    ``extra_sources``: rule files added as ``yaml file://...`` lines, as README.md tells a user.
    Runs ``rosdep update``; returns the environment.
    """
    snapshot = rosdistro_snapshot()
    out = subprocess.run(['bash', str(snapshot / 'setup.sh'), str(scratch)], check=True,
                         capture_output=True, text=True).stdout
    # without the prefixes of installed ROS packages: with --ignore-src rosdep leaves out the
    # keys of the packages it finds there (here the venv's ROS wheels), and every key is checked
    env = {k: v for k, v in os.environ.items()
           if k not in ('AMENT_PREFIX_PATH', 'ROS_PACKAGE_PATH', 'CMAKE_PREFIX_PATH',
                        'COLCON_PREFIX_PATH')}
    for line in out.splitlines():
        words = shlex.split(line)
        if words and words[0] == 'export':
            env.update(word.split('=', 1) for word in words[1:])
    sources = Path(env['ROSDEP_SOURCE_PATH']) / '20-default.list'
    with open(sources, 'a', encoding='utf-8') as f:
        for path in extra_sources:
            f.write(f'yaml file://{Path(path).resolve()}\n')
    env['PATH'] = os.pathsep.join([str(tools_bin()), env.get('PATH', '')])
    update = subprocess.run(['rosdep', 'update', '--rosdistro', 'jazzy'], env=env,
                            capture_output=True, text=True, timeout=300)
    if update.returncode != 0:
        raise RuntimeError('rosdep update failed:\n' + update.stdout + update.stderr)
    return env


if __name__ == '__main__':
    try:
        print(tools_bin())
    except Unavailable as exc:
        print(f'release-tools: {exc}', file=sys.stderr)
        sys.exit(1)
