# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""``plant_with_recorder``: the plant and the recorder composed into one process.

As rosbag2 composes its recorder with the nodes it records, this executable runs
:class:`~hydraulic_axis.nodes.plant.PlantNode` (node ``plant``) and
:class:`~hydraulic_axis.nodes.recorder.node.RecorderNode` (node ``recorder``) in one process. The
plant's outputs reach the bag in memory (:mod:`hydraulic_axis.nodes.plant.tap`) and are still
published through the middleware for everyone else; every other topic (``valve_command``,
``/clock``, ``/diagnostics``, ...) is recorded through subscriptions, as by ``recorder_node``.
Under the simulated clock the plant's flow control waits for the in-memory reader as for a
reliable subscriber, so nothing is lost and no middleware take is paid per message.

Both nodes take the process's ROS arguments (a parameter file's ``plant:`` and ``recorder:``
sections, ``-p name:=value`` for a parameter of either): ``ros2 run hydraulic_axis
plant_with_recorder --ros-args -r __ns:=/hydraulic_axis -p output:=my_bag -p
clock_mode:=simulated -p use_sim_time:=true``.

The main thread drains the recorder every ``drain_period`` and turns the executor of both
nodes every :data:`hydraulic_axis.nodes.recorder.main.SPIN_PERIOD` (services, parameters,
discovery); the plant steps in its own thread. SIGINT / SIGTERM stop the plant first, then the
recorder takes what is left and closes the bag. The recorder's ``~/stop`` closes the bag and
detaches it from the plant, which keeps running. Exit status EXIT_OK, EXIT_USAGE for bad
parameters or an existing bag, EXIT_FAILURE when the step loop failed or the bag could not be
written (:mod:`hydraulic_axis.errors`).
"""

import sys

from hydraulic_axis.errors import EXIT_FAILURE, EXIT_OK
from hydraulic_axis.model.jit import without_blas
from hydraulic_axis.nodes.plant import PlantNode
from hydraulic_axis.nodes.recorder.main import close_reporting, drain_loop
from hydraulic_axis.nodes.recorder.node import RecorderFailure, RecorderNode
from hydraulic_axis.ros.node_main import NodeMain


SIMULATED_SWITCH_INTERVAL = 0.005  # [s] sys.setswitchinterval under the simulated clock


class PlantWithRecorderMain(NodeMain):
    """Plant and recorder until SIGINT / SIGTERM (see the module docstring)."""

    name = 'plant_with_recorder'
    switch_interval = None   # set once the plant's clock mode is known
    failures = (RecorderFailure,)

    def __init__(self):
        super().__init__()
        self.plant = self.recorder = None

    def build(self, stop):
        plant = self.plant = PlantNode()
        self.nodes.append(plant)
        # The stepping thread and the recorder's drain share the GIL. In real time the step
        # must not wait long for it (hand it over every 0.1 ms); under the simulated clock only
        # throughput counts, and Python's default 5 ms spares a handover every 0.1 ms
        # (the figures: doc/ros.md, "Where the time goes").
        sys.setswitchinterval(SIMULATED_SWITCH_INTERVAL if plant.simulated else 1e-4)
        plant.on_exit = stop.set
        self.nodes.extend(plant.composed_nodes)   # a controller composed with the plant
        tap = plant.attach_tap()
        self.recorder = RecorderNode(drain_timer=False, taps=tap.by_full_name(),
                                     siblings=list(self.nodes))
        self.nodes.append(self.recorder)
        tap.keep(self.recorder.tapped_topics)
        tap.set_limit(self.recorder.queue_depth)

    def serve(self, stop):
        self.plant.start()
        drain_loop(self.recorder, self.executor, stop, when_done=self.plant.detach_tap)
        return EXIT_FAILURE if self.plant.failed else EXIT_OK

    def log_failure(self, exc):
        self.recorder.get_logger().error(str(exc))

    def finish(self, status):
        plant = self.plant
        started = plant._thread.ident is not None
        plant.stop()
        if plant.failed:
            status = status or EXIT_FAILURE
        if started:
            plant.log_statistics()
        # the recorder takes what the plant left in the tap, then closes the bag
        if self.recorder is not None and not close_reporting(self.recorder):
            status = EXIT_FAILURE
        return status, plant.publishers() + [
            pub for controller, _ in plant.composed for pub in controller.publishers()]

    def release(self):
        if self.recorder is not None:
            self.recorder.release_subscriptions()


def main(args=None):
    """Run plant and recorder until SIGINT / SIGTERM (:class:`PlantWithRecorderMain`)."""
    without_blas()   # the kernel uses none: numba's check would import scipy.linalg
    return PlantWithRecorderMain().run(args)


if __name__ == '__main__':
    from hydraulic_axis.ros.startup import plant_with_recorder

    raise SystemExit(plant_with_recorder())
