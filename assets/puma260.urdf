<?xml version="1.0"?>
<!--
  Unimation PUMA 260 with a parallel-jaw gripper and a hand camera, for the
  eyeinhand simulated cell.

  Kinematics (data): standard Denavit-Hartenberg model A of
  shared/reference/puma260.md (UPenn MEAM 520 course model), in metres:
      joint  alpha    a        d        theta offset
        1    +pi/2    0        0.3302   0
        2     0       0.2032  -0.0635   0
        3    -pi/2    0       -0.0635   0
        4    +pi/2    0        0.2032   0
        5    +pi/2    0        0        +pi/2
        6     0       0        0.0635   0
  Joint i's <origin> is the constant part of DH row i-1,
  Tz(d) Tx(a) Rx(alpha), followed by Rz(theta offset of joint i); the joint
  then rotates about its own z axis. The fixed joint "flange" is row 6's
  Tz(d6): link "flange" is DH frame 6.
  Joint limits (data): table B of the same course ("PUMA260: Link Lengths and
  Joint Angle Limits"), in radians.
  Velocity limits: the "RP260" figures (2.077 2.077 2.862 10.07 7.52 6.93
  rad/s); effort limits are placeholders (nothing in the project reads them).

  ESTIMATES, not data: link geometry (simple solids sized to the DH lengths),
  link masses and inertias (Corke's PUMA 560 figures scaled down; solid-box
  inertias of the visual boxes), the whole gripper (palm, two prismatic
  fingers 20 mm wide, 6 mm thick, 50 mm long, 0 to 25 mm travel each) and
  the tool point between the fingertips.

  The hand-camera joint's origin below is only a placeholder: the camera
  mount (hand-eye transform) is a parameter of each scenario
  (eyeinhand::sim::Scenario::camera_mount) and the testbed ignores this one.
-->
<robot name="puma260">
  <material name="arm_grey"><color rgba="0.75 0.75 0.72 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="finger"><color rgba="0.35 0.35 0.38 1"/></material>

  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="8.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.09" length="0.1"/></geometry>
      <material name="dark"/></visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="1.9198621771937625" effort="20" velocity="2.077"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0 0 0.2"/><mass value="4.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.005"/></inertial>
    <visual><origin xyz="0 0 0.215"/><geometry><cylinder radius="0.05" length="0.23"/></geometry>
      <material name="arm_grey"/></visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.3302" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3089969389957472" upper="4.1887902047863905" effort="20" velocity="2.077"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0.1016 0 -0.0635"/><mass value="2.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/></inertial>
    <visual><origin xyz="0.1016 0 -0.0635"/><geometry><box size="0.26 0.06 0.05"/></geometry>
      <material name="arm_grey"/></visual>
    <visual><origin xyz="0 0 -0.03"/><geometry><cylinder radius="0.04" length="0.07"/></geometry>
      <material name="arm_grey"/></visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.2032 0 -0.0635" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.1015237421866741" upper="1.0471975511965976" effort="10" velocity="2.862"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0.1 -0.0635"/><mass value="0.8"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.003"/></inertial>
    <visual><origin xyz="0 0.1016 -0.0635"/><geometry><box size="0.045 0.2032 0.045"/></geometry>
      <material name="arm_grey"/></visual>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0 0 -0.0635" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-10.122909661567112" upper="0.6981317007977318" effort="2" velocity="10.07"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0 0 0.17"/><mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
    <visual><origin xyz="0 0 0.18"/><geometry><cylinder radius="0.022" length="0.04"/></geometry>
      <material name="dark"/></visual>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0.2032" rpy="0 -1.5707963267948966 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.5235987755982988" upper="3.490658503988659" effort="2" velocity="7.52"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.02" length="0.045"/></geometry>
      <material name="dark"/></visual>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.752457891787808" upper="5.1487212933832724" effort="1" velocity="6.93"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0 0 0.04"/><mass value="0.09"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00002"/></inertial>
    <visual><origin xyz="0 0 0.04"/><geometry><cylinder radius="0.016" length="0.047"/></geometry>
      <material name="arm_grey"/></visual>
  </link>

  <joint name="flange" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0.0635" rpy="0 0 0"/>
  </joint>
  <link name="flange">
    <inertial><origin xyz="0 0 0.01"/><mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><box size="0.05 0.08 0.02"/></geometry>
      <material name="dark"/></visual>
  </link>

  <joint name="finger_left_joint" type="prismatic">
    <parent link="flange"/><child link="finger_left"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.025" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_left">
    <inertial><origin xyz="0 0.003 0.045"/><mass value="0.02"/>
      <inertia ixx="0.000004" ixy="0" ixz="0" iyy="0.000005" iyz="0" izz="0.000001"/></inertial>
    <visual><origin xyz="0 0.003 0.045"/><geometry><box size="0.02 0.006 0.05"/></geometry>
      <material name="finger"/></visual>
  </link>

  <joint name="finger_right_joint" type="prismatic">
    <parent link="flange"/><child link="finger_right"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.025" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_right">
    <inertial><origin xyz="0 -0.003 0.045"/><mass value="0.02"/>
      <inertia ixx="0.000004" ixy="0" ixz="0" iyy="0.000005" iyz="0" izz="0.000001"/></inertial>
    <visual><origin xyz="0 -0.003 0.045"/><geometry><box size="0.02 0.006 0.05"/></geometry>
      <material name="finger"/></visual>
  </link>

  <joint name="tool" type="fixed">
    <parent link="flange"/><child link="tool"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>

  <joint name="hand_camera_mount" type="fixed">
    <parent link="flange"/><child link="hand_camera"/>
    <origin xyz="-0.06 0 0.02" rpy="0 0 0"/>
  </joint>
  <link name="hand_camera">
    <visual><origin xyz="0 0 -0.015"/><geometry><box size="0.03 0.03 0.03"/></geometry>
      <material name="dark"/></visual>
  </link>
</robot>
