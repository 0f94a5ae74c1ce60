# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 hydraulic_axis maintainers
"""Example of the ROS 2 convention for topic-level tests: a ``launch_testing`` test of a controller
of your own (test/example_p_controller.py) against the plant (doc/ros.md, "A launch_testing test
of your own controller").

``generate_test_description`` starts the plant (simulated clock, 3 s of plant time, then it exits)
and the controller with a launch description; the test cases run while they run (and once more
after shutdown) and judge the topics by the plant's own stamps, so the machine's speed does not
matter. Runs with pytest where launch_testing and launch_ros are installed (a Jazzy machine, or
``make ros-tools``), and skips elsewhere; ``launch_test test/test_launch_testing_example.py``
runs it too.
"""

import contextlib
from pathlib import Path
import sys
import unittest

import pytest
from sensor_msgs.msg import JointState

from hydraulic_axis.testing import executable, isolated_domain, Observer, plant_topics, stamp_ns

try:
    import launch
    import launch_ros.actions
    import launch_testing.actions
    import launch_testing.asserts
except ImportError as exc:
    pytest.skip(f'{exc.name} is not installed (ROS 2 Jazzy tools: `make ros-tools` installs '
                'them where ../shared/ros-tools exists)', allow_module_level=True)

HERE = Path(__file__).resolve().parent
PRESET = HERE.parent / 'config' / 'paper_simulation.yaml'
TARGET = 0.1           # [m]
BAND = 0.002           # [m] reached: this close to the target
OVERSHOOT = 0.005      # [m] at most this far off after reaching it (measured 1.9-2.2 mm)
SETTLED = 0.0005       # [m] from 2 s of plant time on (measured 0.04 mm)
SUPPLY = 210e5         # [Pa] gauge, paper_simulation
ATMOSPHERE = 101325.0  # [Pa]
_DOMAIN = contextlib.ExitStack()   # the isolated domain, held from launch to the last test


def plant_node(**kwargs):
    """The installed plant: through the ament index after ``colcon build`` and ``source``
    (as ``ros2 run`` finds it), else this repository's venv executable."""
    from ament_index_python.packages import get_package_prefix, PackageNotFoundError
    try:
        get_package_prefix('hydraulic_axis')
        return launch_ros.actions.Node(package='hydraulic_axis', executable='plant_node',
                                       **kwargs)
    except PackageNotFoundError:
        return launch_ros.actions.Node(executable=executable('plant_node'), **kwargs)


@pytest.mark.launch_test
def generate_test_description():
    # a ROS domain of its own; os.environ carries it to the launched processes and this one
    _DOMAIN.enter_context(isolated_domain())
    plant = plant_node(
        name='plant', namespace='hydraulic_axis', output='screen',
        parameters=[str(PRESET), {'clock_mode': 'simulated', 'stop_after': 3.0,
                                  # time stays at 0 until the test's observer listens
                                  'sync_min_subscribers': 1}])
    controller = launch_ros.actions.Node(
        executable=sys.executable, arguments=[str(HERE / 'example_p_controller.py')],
        name='p_controller', namespace='hydraulic_axis', output='screen',
        parameters=[{'use_sim_time': True, 'target': TARGET, 'kp': 20.0}])
    # The plant ends the experiment (stop_after). No Shutdown on its exit: launch_testing shuts
    # the launch down once the test methods below have returned, and fails those still running
    # when a launch ends before ("Launch stopped before the active tests finished"), which a
    # Shutdown on the plant's exit made a race between the test's last lines and the
    # controller's exit (lost once in a fresh-clone `make test`).
    return launch.LaunchDescription([
        plant, controller, launch_testing.actions.ReadyToTest(),
    ]), {'plant': plant, 'controller': controller}


class TestPControllerAgainstThePlant(unittest.TestCase):

    def test_piston_reaches_the_target_and_pressures_stay_in_range(self, proc_info, plant):
        topics = dict(plant_topics(), valve_state=JointState)
        with Observer(namespace='/hydraulic_axis') as obs:
            for topic, msg_type in topics.items():
                obs.subscribe(topic, msg_type)
            # wall-clock limit only against a hang: the judgement is in plant time
            proc_info.assertWaitForShutdown(process=plant, timeout=180)
            obs.drain()
            states = obs.values('joint_states')
            pressures = obs.values('pressure_a') + obs.values('pressure_b')

        stamps = [stamp_ns(m) * 1e-9 for m in states]
        positions = [m.position[0] for m in states]
        self.assertEqual(stamps[0], 0.0)   # everything from step 0
        self.assertGreaterEqual(stamps[-1], 2.99)
        reached = next((t for t, x in zip(stamps, positions) if abs(x - TARGET) < BAND), None)
        self.assertIsNotNone(reached, f'never within {BAND} m of the target')
        self.assertLess(reached, 1.5, 'target not reached within 1.5 s of plant time')
        after = [x for t, x in zip(stamps, positions) if t >= reached]
        self.assertLess(max(abs(x - TARGET) for x in after), OVERSHOOT, 'overshoot')
        settled = [x for t, x in zip(stamps, positions) if t >= 2.0]
        self.assertLess(max(abs(x - TARGET) for x in settled), SETTLED, 'not settled at 2 s')
        absolute = [m.fluid_pressure for m in pressures]
        self.assertGreater(min(absolute), 0.0)                        # no negative pressure
        self.assertLess(max(absolute), ATMOSPHERE + 1.05 * SUPPLY)    # nothing above supply


@launch_testing.post_shutdown_test()
class TestAfterShutdown(unittest.TestCase):

    def test_every_process_exited_0(self, proc_info):
        launch_testing.asserts.assertExitCodes(proc_info)

    @classmethod
    def tearDownClass(cls):
        _DOMAIN.close()
