<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hydraulic_axis</name>
  <version>0.1.0</version>
  <description>
    Simulated laboratory hydraulic servo axis (4/3 solenoid valve + differential cylinder,
    Gregov and Siminiati 2010): a 1 kHz plant node, a timed valve-command node, an MCAP
    recorder, and tools to replay bags and compare simulations with measurements.
  </description>
  <maintainer email="hydraulic-axis@example.com">hydraulic_axis maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- Keys: the rosdistro database (ros/rosdistro rosdep/*.yaml, jazzy/distribution.yaml) where
       it has one; the *-pip keys are defined in rosdep/hydraulic_axis.yaml (README.md, "Installing
       in a ROS 2 workspace"). test/test_rosdep.py resolves them all with rosdep and checks that
       every module the package, its launch files and its tests import is declared here. -->
  <!-- setup.py -->
  <buildtool_depend>python3-setuptools</buildtool_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- hydraulic-axis run reserves its ROS domain with it (hydraulic_axis/ros/processes.py) -->
  <exec_depend>domain_coordinator</exec_depend>
  <!-- the launch files of launch/ and `ros2 launch hydraulic_axis ...` -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <!-- MCAP bags: the reader (mcap) and the chunk compressions of the reader and the writer -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-zstandard-pip</exec_depend>
  <exec_depend>python3-lz4-pip</exec_depend>
  <!-- hydraulic-axis fit / sweep (imported only by those commands). package.xml has no optional
       groups: they are run dependencies, so that `rosdep install` gives every documented command
       (README.md, "Installing in a ROS 2 workspace", says why). -->
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-cloudpickle-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-psutil</test_depend>
  <test_depend>python3-coverage</test_depend>
  <test_depend>python3-catkin-pkg</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>urdfdom_py</test_depend>
  <test_depend>launch_testing</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-flake8</test_depend>
  <test_depend>python3-flake8-import-order</test_depend>
  <test_depend>python3-flake8-quotes</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
