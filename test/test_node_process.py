# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""NodeProcess.stop on a process that does not end: its stacks in the log, then the end.

A node that hangs on Ctrl-C (seen: a recorder_node blocked inside a DDS call after its peer
exited) must leave evidence of where it hung; a plain SIGKILL left none. A Python child that
ignores SIGINT stands in for it.
"""

import signal
import sys

from hydraulic_axis.ros.processes import NodeProcess

HANG = ('import signal, time\n'
        'signal.signal(signal.SIGINT, signal.SIG_IGN)\n'
        'print("up", flush=True)\n'
        'def stuck_here():\n'
        '    time.sleep(120)\n'
        'stuck_here()\n')


def test_a_process_that_ignores_sigint_is_aborted_with_its_stacks_in_the_log(tmp_path):
    from hydraulic_axis.testing import wait_for

    process = NodeProcess(sys.executable, args=['-c', HANG], log_dir=tmp_path)
    wait_for(lambda: 'up' in process.output(), 30, what='the child')
    assert process.stop(timeout=1.0) == -signal.SIGABRT
    log = process.output()
    assert 'Fatal Python error: Aborted' in log, log
    assert 'in stuck_here' in log, log
