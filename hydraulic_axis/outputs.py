# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Output directories and files of the command-line tools: created once, replaced without loss,
never someone else's.

:func:`prepare_out_dir` is the one way a command creates its ``--out`` directory (refusing
one that holds an earlier run's outputs); :func:`new_run_dir` claims a fresh time-stamped
directory.

A tool writes its files into a directory through :class:`OwnedOutputs`. Each new file is first
written completely under a temporary name beside its final one and then moved over it with
``os.replace`` (atomic on POSIX): a crash, a full disk or a Ctrl-C leaves the old file as it
was. The directory's manifest ``.hydraulic-axis-outputs.json`` records the SHA-256 of every
file a tool wrote; an existing file is overwritten only when the manifest lists it with its
present content. Any other file of the same name (the user's own, or one edited since) is
refused with a :class:`~hydraulic_axis.errors.UserError` before anything is written.
"""

import datetime
import hashlib
import json
import os
from pathlib import Path

from hydraulic_axis.errors import UserError

MANIFEST = '.hydraulic-axis-outputs.json'


def prepare_out_dir(out, earlier=(), advice='choose another directory or remove it',
                    option='--out') -> Path:
    """Create the output directory ``out`` (with its parents) and return it as a Path.

    Refused with a :class:`~hydraulic_axis.errors.UserError` naming ``option`` when ``out``
    already holds one of the names ``earlier`` (an earlier run's outputs; ``advice`` says what
    to do instead) or cannot be created.
    """
    out = Path(out)
    existing = [name for name in earlier if (out / name).exists()]
    if existing:
        raise UserError(f'{option} {out}: already holds {", ".join(existing)} from an earlier '
                        f'run; {advice}')
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f'{option} {out}: cannot create directory ({exc.strerror})') from None
    return out


def new_run_dir(runs, now=None) -> Path:
    """Create and return ``runs/<UTC date-time>``, or ``...-2``, ``-3``, ... when taken.

    ``mkdir`` without ``exist_ok`` is the claim: of two runs started in the same second
    (processes or threads), each gets its own directory.
    """
    now = now or datetime.datetime.now(datetime.timezone.utc)
    stamp = now.strftime('%Y%m%dT%H%M%SZ')
    runs.mkdir(parents=True, exist_ok=True)
    for n in range(1, 10000):
        out = runs / (stamp if n == 1 else f'{stamp}-{n}')
        try:
            out.mkdir()
        except FileExistsError:
            continue
        return out
    raise UserError(f'{runs}: 9999 runs in the second {stamp} already; use --out')


def _sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, 'rb') as f:
        for block in iter(lambda: f.read(1 << 20), b''):
            digest.update(block)
    return digest.hexdigest()


class OwnedOutputs:
    """The files ``tool`` writes into ``directory`` (created when missing).

    Parameters
    ----------
    directory : str or Path
        Output directory.
    tool : str
        Name of the writing command (``simulate``, ``compare``), kept in the manifest.
    option : str
        The command-line option that named the directory, for error messages.
    """

    def __init__(self, directory, tool, option='--out'):
        self.directory = Path(directory)
        self.tool = tool
        self.option = option
        self.manifest_path = self.directory / MANIFEST

    def _read_manifest(self) -> dict:
        if not self.manifest_path.exists():
            return {}
        try:
            data = json.loads(self.manifest_path.read_text(encoding='utf-8'))
            files = data['files']
            if not all(isinstance(v, list) for v in files.values()):
                raise TypeError
            return files
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            raise UserError(f'{self.option} {self.directory}: {MANIFEST} is not a manifest of '
                            f'hydraulic-axis outputs; remove it or choose another '
                            f'directory') from None

    def _write_manifest(self, files) -> None:
        tmp = self.directory / f'.{MANIFEST}.tmp-{os.getpid()}'
        tmp.write_text(json.dumps({'files': files, 'note': 'files written by hydraulic-axis; '
                                   'a file listed here with its SHA-256 may be replaced'},
                                  indent=1, sort_keys=True) + '\n', encoding='utf-8')
        os.replace(tmp, self.manifest_path)

    def check(self, names) -> None:
        """Refuse (UserError) if any of ``names`` exists and was not written by a tool."""
        files = self._read_manifest()
        for name in names:
            path = self.directory / name
            if not (path.exists() or path.is_symlink()):
                continue
            if path.is_symlink() or not path.is_file():
                raise UserError(f'{self.option}: {path} exists and is not a regular file; '
                                f'not replaced')
            if _sha256(path) not in files.get(name, ()):
                raise UserError(f'{self.option}: {path} exists and was not written by '
                                f'hydraulic-axis (or was changed since); not overwritten: '
                                f'move it away or choose another directory')

    def write(self, writers) -> list:
        """Write every file of ``writers`` ({name: function(path)}); their final paths.

        All new files are written (under temporary names) before the first old one is
        replaced; the manifest accepts old and new content while the files are swapped, so
        an interruption at any point leaves files the next run may replace.
        """
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f'{self.option} {self.directory}: cannot create directory '
                            f'({exc.strerror})') from None
        self.check(writers)
        temps = {}
        try:
            for name, writer in writers.items():
                stem, dot, suffix = name.rpartition('.')
                tmp = self.directory / (f'.{stem}.tmp-{os.getpid()}{dot}{suffix}' if dot
                                        else f'.{name}.tmp-{os.getpid()}')
                temps[name] = tmp
                writer(tmp)
            files = self._read_manifest()
            new = {name: _sha256(tmp) for name, tmp in temps.items()}
            for name, digest in new.items():
                old = files.get(name, [])
                files[name] = old + [digest] if digest not in old else old
            self._write_manifest(files)
            for name, tmp in temps.items():
                os.replace(tmp, self.directory / name)
            for name, digest in new.items():
                files[name] = [digest]
            self._write_manifest(files)
        finally:
            for tmp in temps.values():
                if tmp.exists():
                    tmp.unlink()
        return [self.directory / name for name in writers]
