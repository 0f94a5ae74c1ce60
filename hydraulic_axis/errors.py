# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The exception type for mistakes a user can correct, and the exit statuses of the tools.

Command-line tools print a UserError's message as one line and exit with status 2; nodes log
it and refuse the request. Anything else escaping is a bug: ``hydraulic-axis`` writes its
traceback to a log file, prints one line pointing at it and exits with EXIT_INTERNAL_ERROR.

Exit statuses of ``hydraulic-axis`` (every subcommand; a stdout pipe closed by its reader,
``hydraulic-axis info BAG | head -1``, changes none of them and is not an error):

=====  ==================================================================================
0      done; for ``compare`` and ``run``: every measured feature within tolerance
1      ``compare`` / ``run``: the verdict, some feature outside its tolerance; ``fit``: not
       converged, a feature outside, the model does not fit the data (s^2 > 2) or the
       intervals not valid (stick-slip, failed probes)
2      bad input (argument, file, value): one line on stderr says what and where; also
       ``compare`` on a truncated or unfinished bag (SIM or measurement): it compares what
       the bag holds, prints and writes the report marked NO VERDICT, one line per damaged
       file on stderr; ``fit`` refuses such a measurement before anything runs. ``info`` and
       ``replay`` summarise / publish what such a bag holds, with one warning line on stderr,
       and keep their status 0 (they describe or play a file; they pass no verdict). A file
       that is not a bag or trace at all (foreign) is bad input for all of them
3      ``run``: a node failed to start or died (named, its last log lines quoted); ``fit`` /
       ``sweep``: the Dask cluster had no worker (or no scheduler) for 20 s (what finished
       is written and kept for ``--resume``)
70     internal error, a bug (EX_SOFTWARE of sysexits.h): traceback in the log file named
130    interrupted (Ctrl-C)
=====  ==================================================================================

Exit statuses of the node executables (``plant_node``, ``valve_command_node``,
``recorder_node``, ``position_controller_node``, ``plant_with_recorder``;
:mod:`hydraulic_axis.ros.node_main`): EXIT_OK after a normal stop (SIGINT, SIGTERM, ``~/stop``, the
program done), EXIT_FAILURE when the node's work failed (the step loop, a bag that could not be
written), EXIT_USAGE for a bad parameter or an existing bag (one error line).
"""

EXIT_OK = 0
EXIT_VERDICT = 1
EXIT_FAILURE = 1   # a node executable: its work failed (table above)
EXIT_USAGE = 2
EXIT_NODE_FAILURE = 3
EXIT_INTERNAL_ERROR = 70
EXIT_INTERRUPTED = 130


class UserError(Exception):
    """A mistake in user input; the message says what was wrong, where, and what would be right."""
