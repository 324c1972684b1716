<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hvtir_vibration</name>
  <version>0.1.0</version>
  <description>
    Real-time prediction and measurement of the rigid-flexible coupled vibration of a
    fly-climb-slide inspection robot (HVTIR) landing on a high-voltage transmission line:
    a mass-stiffness-damping model node, an MPU6050 I2C driver node and a comparator node.
  </description>
  <maintainer email="maintainers@users.noreply.github.com">hvtir_vibration maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- /tf_static: each IMU frame on the link it is mounted on (REP 105) -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <!-- launch/hvtir.launch.py (bringup needs neither) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-smbus2</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the mcap package reads a cut-short or damaged bag as a stream (replay's salvage); rosdistro has
       no key for it alone, and this pip key depends on it -->
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
