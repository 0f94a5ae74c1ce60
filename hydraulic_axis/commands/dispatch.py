# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``hydraulic-axis``: the package's command-line tools, one subcommand per module.

Each subcommand module provides ``add_arguments(parser)`` and ``run(args) -> int`` (and may
provide ``normalize_argv(argv)``, applied before parsing) and raises
:class:`hydraulic_axis.errors.UserError` for mistakes the user can correct; this dispatcher
turns those into one line on stderr and exit status 2. Any other exception is a bug: its
traceback goes to a log file (the run's ``logs/`` directory for ``run``, else the ROS log
directory), stderr gets one line naming that file, and the exit status is 70, never one of
the verdicts 0/1 (see :mod:`hydraulic_axis.errors` for every status).
"""

import argparse
import datetime
import importlib
import os
from pathlib import Path
import signal
import sys
import traceback

from hydraulic_axis import interrupts
from hydraulic_axis.errors import EXIT_INTERNAL_ERROR, EXIT_INTERRUPTED, EXIT_USAGE, UserError

SUBCOMMANDS = {
    'simulate': ('hydraulic_axis.commands.simulate',
                 'run the model offline (no ROS) and write a trace'),
    'run': ('hydraulic_axis.commands.run',
            'run the lab experiment over ROS 2, record and compare'),
    'servo': ('hydraulic_axis.commands.servo',
              'position loop over ROS 2, composed with the plant, against the offline loop'),
    'compare': ('hydraulic_axis.commands.compare',
                'compare a simulated trace or bag with measurements'),
    'info': ('hydraulic_axis.commands.info', 'summarise a bag (like ros2 bag info)'),
    'replay': ('hydraulic_axis.commands.replay', 'publish a bag again with its recorded timing'),
    'reindex': ('hydraulic_axis.commands.reindex', 'rewrite a truncated bag into a complete one'),
    'fit': ('hydraulic_axis.commands.fit', 'fit model parameters to measurements, with intervals'),
    'sweep': ('hydraulic_axis.commands.sweep', 'parameter study and sensitivity ranking (Dask)'),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f'{self.prog}: error: {message}\n')


def build_parser(command=None) -> argparse.ArgumentParser:
    """Build the parser; only the module of ``command`` is imported (start-up stays fast)."""
    parser = _Parser(prog='hydraulic-axis', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', parser_class=_Parser)
    sub.required = True
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        sub_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            module = importlib.import_module(module_name)
            module.add_arguments(sub_parser)
            sub_parser.set_defaults(_module=module)
    return parser


def parse_args(argv) -> argparse.Namespace:
    argv = list(argv)
    command = next((a for a in argv if not a.startswith('-')), None)
    parser = build_parser(command)
    if command in SUBCOMMANDS:
        module = importlib.import_module(SUBCOMMANDS[command][0])
        argv = getattr(module, 'normalize_argv', list)(argv)
    return parser.parse_args(argv)


def crash_log_dir(args) -> Path:
    """Where an internal error's traceback goes: ``args._log_dir`` (set by ``run`` once its
    output directory exists), else ``$ROS_LOG_DIR``, ``$ROS_HOME/log`` or ``~/.ros/log``."""
    log_dir = getattr(args, '_log_dir', None)
    if log_dir is not None:
        return Path(log_dir)
    if os.environ.get('ROS_LOG_DIR'):
        return Path(os.environ['ROS_LOG_DIR'])
    ros_home = os.environ.get('ROS_HOME') or os.path.join(os.path.expanduser('~'), '.ros')
    return Path(ros_home) / 'log'


def write_crash_log(args, argv, text) -> Path:
    """Write ``text`` (a traceback) to a new file in :func:`crash_log_dir`; its path."""
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%dT%H%M%SZ')
    name = f'hydraulic-axis-{args.command}-error-{stamp}-{os.getpid()}.log'
    for directory in (crash_log_dir(args), Path.cwd()):
        try:
            directory.mkdir(parents=True, exist_ok=True)
            path = directory / name
            with open(path, 'x', encoding='utf-8') as f:
                f.write(f'hydraulic-axis {" ".join(argv)}\n{text}')
            return path
        except OSError:
            continue
    return None


class ClosedPipeSafe:
    """``sys.stdout`` that outlives its reader: once the pipe is closed (``hydraulic-axis info
    BAG | head -1``) what is still written goes to /dev/null, and the command ends with its own
    exit status, nothing on stderr (a closed pipe is the reader's choice, not an error)."""

    def __init__(self, stream):
        self._stream = stream
        self.closed_pipe = False

    def write(self, text):
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._drop()
            return len(text)

    def flush(self):
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._drop()

    def _drop(self):
        self.closed_pipe = True
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self._stream.fileno())
            os.close(devnull)
        except (OSError, ValueError):
            pass

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose reader has closed it (then silenced, see
    :class:`ClosedPipeSafe`): a BrokenPipeError of another pipe or socket is a bug."""
    import select
    stream = sys.stdout
    if getattr(stream, 'closed_pipe', False):
        return True
    try:
        poller = select.poll()
        poller.register(stream.fileno(), select.POLLOUT)
        gone = any(events & select.POLLERR for _, events in poller.poll(0))
    except (AttributeError, OSError, ValueError):
        return False
    if gone and isinstance(stream, ClosedPipeSafe):
        stream._drop()
    return gone


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    # SIGINT is KeyboardInterrupt, also when inherited ignored (hydraulic_axis.interrupts)
    interrupts.handle((signal.SIGINT,), signal.default_int_handler)
    if sys.stdout is not None and not isinstance(sys.stdout, ClosedPipeSafe):
        sys.stdout = ClosedPipeSafe(sys.stdout)
    args = parse_args(argv)
    try:
        status = int(args._module.run(args) or 0)
        sys.stdout.flush()
        return status
    except UserError as exc:
        print(f'hydraulic-axis {args.command}: error: {exc}', file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except Exception as exc:
        if isinstance(exc, BrokenPipeError) and _stdout_reader_gone():
            return 0  # written to sys.stdout's buffer directly, after its reader went away
        path = write_crash_log(args, argv, traceback.format_exc())
        where = f'traceback in {path}' if path else 'traceback follows'
        first = (str(exc).splitlines() or [''])[0]
        print(f'hydraulic-axis {args.command}: internal error (a bug, exit status '
              f'{EXIT_INTERNAL_ERROR}): {type(exc).__name__}: {first}; {where}', file=sys.stderr)
        if path is None:
            traceback.print_exc()
        return EXIT_INTERNAL_ERROR


def console() -> int:
    """The ``hydraulic-axis`` executable: :func:`main`; ``run`` then ends the process at once.

    When ``run`` returns, its nodes are stopped, its ROS context is shut down and every file is
    closed; tearing down the interpreter's modules (numba, matplotlib, rclpy, ...) would only
    add about 0.4 s to every run.
    """
    argv = sys.argv[1:]
    status = main(argv)
    if argv[:1] == ['run']:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


if __name__ == '__main__':
    sys.exit(console())
