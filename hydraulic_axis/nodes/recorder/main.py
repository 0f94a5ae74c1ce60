# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""The ``recorder_node`` executable: the drain loop and :func:`main` (:class:`RecorderMain`).

See :mod:`hydraulic_axis.nodes.recorder` for why the subscriptions are drained in batches by this
loop and not by per-message callbacks.
"""

import gc
import time

import rclpy

from hydraulic_axis.errors import EXIT_FAILURE, EXIT_OK
from hydraulic_axis.nodes.recorder.node import RecorderFailure, RecorderNode
from hydraulic_axis.ros.node_main import NodeMain

SPIN_PERIOD = 0.05  # main(): executor turns for services, discovery and events [s]


def drain_loop(node, executor, stop, when_done=None):
    """Drain ``node`` every ``drain_period`` and turn ``executor`` every :data:`SPIN_PERIOD`
    (steady clock) until ``stop`` is set or the context shuts down; then drain a last time.

    Once the recorder is closed (``~/stop``) the loop ends too, unless ``when_done`` is given:
    then it is called at every executor turn from then on and the executor keeps turning (a
    recorder hosted beside other nodes, :mod:`hydraulic_axis.nodes.plant_with_recorder`).
    """
    period = node.drain_period
    next_drain = next_spin = time.monotonic()
    while not stop.is_set() and rclpy.ok() and (when_done is not None or not node.done):
        now = time.monotonic()
        if now >= next_drain and not node.done:
            node.drain()
            next_drain = max(next_drain + period, now)
        if now >= next_spin:
            executor.spin_once(timeout_sec=0.0)
            next_spin = now + SPIN_PERIOD
            if node.done and when_done is not None:
                when_done()
        delay = min(next_drain, next_spin) - time.monotonic()
        if delay > 0:
            stop.wait(delay)
    if rclpy.ok() and not node.done:
        node.drain()
        for _ in range(10):   # message-lost events still queued in the executor
            executor.spin_once(timeout_sec=0.0)


def close_reporting(node) -> bool:
    """Close the bag of an executable's recorder; a bag that cannot be finished is logged as an
    error (False). The subscriptions stay until the teardown watchdog is armed
    (:meth:`RecorderMain.release`)."""
    try:
        node.close(release=False)
    except RecorderFailure as exc:
        node.get_logger().error(str(exc))
        return False
    return True


class RecorderMain(NodeMain):
    """The recorder until ``~/stop``, SIGINT or SIGTERM; the bag is closed in every case.

    rclpy's own signal handlers are replaced by ones that only end the drain loop, so the final
    drain and the closing log line still have a valid context. Exit status EXIT_OK after a
    normal stop, EXIT_USAGE for a bad parameter or an existing output, EXIT_FAILURE when the
    bag could not be written.
    """

    name = 'recorder'
    switch_interval = None
    failures = (RecorderFailure,)

    def build(self, stop):
        self.nodes.append(RecorderNode(drain_timer=False))

    def serve(self, stop):
        # what start-up allocated is out of the collector's reach: a full collection would walk
        # all of rclpy, numpy and mcap while messages queue up (as in the plant, node.py)
        gc.collect()
        gc.freeze()
        drain_loop(self.nodes[0], self.executor, stop)
        return EXIT_OK

    def finish(self, status):
        if not close_reporting(self.nodes[0]):
            status = EXIT_FAILURE
        return status, []

    def release(self):
        self.nodes[0].release_subscriptions()


def main(args=None):
    """The ``recorder_node`` executable (:class:`RecorderMain`)."""
    return RecorderMain().run(args)


if __name__ == '__main__':
    raise SystemExit(main())
