<?xml version="1.0"?>
<!--
  ABB IRB 1600-6/1.2, written for parry from the figures in shared/reference/irb1600.md.

  Kinematics, position limits and velocities: the ROS-Industrial 6/1.2 model (irb1600.md §1.2,
  §1.3). Every joint origin has zero rpy, so at q = 0 all link frames are parallel to base_link;
  the closed-form IK (include/parry/kinematics.hpp) relies on that, and tools/cell/robot_model
  rejects a URDF that breaks it.

  Inertials: the 250 kg engineering estimate (irb1600.md §2, 1.2 m arm: 245 kg in all, 181.5 kg
  moving); InertialSet kEstimate250. An ESTIMATE, not manufacturer data: masses split from ABB's
  250 kg, COM and inertia from the ROS-I meshes at uniform density (cylinders for link_5 and
  link_6), inertia about the COM in link axes, URDF sign convention. Apart from the inertials
  this file is irb1600_6_12.urdf (the paper's model, kPaperModel); robot_model checks the masses
  against the set the cell config declares.

  Effort: ABB publishes no joint torques. The values below are placeholders, a little above the
  static gravity torques of §2, so that tools which refuse effort="0" accept the file; nothing
  in parry reads them.

  Collision: the primitives of irb1600.md §3, in link frames, enclosing the ROS-I meshes (no
  margin; the cell config adds one). URDF has no capsule, so a capsule is written as a <cylinder>
  over its segment plus a <sphere> of the same radius at each end: other URDF consumers see the
  exact capsule volume, and robot_model turns each such cylinder and its two end spheres back
  into one capsule (a cylinder without both end spheres is an error). A lone <sphere> is a
  capsule of zero length.
-->
<robot name="abb_irb1600_6_12_estimate250">

  <link name="base_link">
    <inertial>
      <origin xyz="-0.101 0.001 0.062" rpy="0 0 0"/>
      <mass value="63.5"/>
      <inertia ixx="1.07" ixy="0" ixz="0.09" iyy="1.85" iyz="0" izz="2.76"/>
    </inertial>
    <collision name="base_box">
      <origin xyz="-0.052 0 0.086" rpy="0 0 0"/>
      <geometry><box size="0.672 0.49 0.172"/></geometry>
    </collision>
  </link>

  <link name="link_1">
    <inertial>
      <origin xyz="0.052 -0.012 0.343" rpy="0 0 0"/>
      <mass value="95.0"/>
      <inertia ixx="2.01" ixy="0.16" ixz="-0.64" iyy="3.25" iyz="0.22" izz="2.29"/>
    </inertial>
    <collision name="frame_box">
      <origin xyz="0.026 0.015 0.388" rpy="0 0 0"/>
      <geometry><box size="0.584 0.36 0.532"/></geometry>
    </collision>
  </link>

  <link name="link_2">
    <inertial>
      <origin xyz="0.000 -0.183 0.202" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="0.84" ixy="0" ixz="0" iyy="0.86" iyz="-0.059" izz="0.065"/>
    </inertial>
    <!-- capsule (0, -0.18, 0) to (0, -0.18, 0.45), radius 0.125 -->
    <collision name="upper_arm_capsule">
      <origin xyz="0 -0.18 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.125" length="0.45"/></geometry>
    </collision>
    <collision name="upper_arm_capsule_end_0">
      <origin xyz="0 -0.18 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.125"/></geometry>
    </collision>
    <collision name="upper_arm_capsule_end_1">
      <origin xyz="0 -0.18 0.45" rpy="0 0 0"/>
      <geometry><sphere radius="0.125"/></geometry>
    </collision>
  </link>

  <link name="link_3">
    <inertial>
      <origin xyz="0.021 0.018 -0.013" rpy="0 0 0"/>
      <mass value="45.0"/>
      <inertia ixx="0.32" ixy="0.022" ixz="-0.008" iyy="0.71" iyz="0.024" izz="0.72"/>
    </inertial>
    <!-- capsule (-0.06, 0.035, -0.02) to (0.18, 0.035, -0.02), radius 0.17; the pitch turns
         the cylinder's z axis onto link x -->
    <collision name="elbow_capsule">
      <origin xyz="0.06 0.035 -0.02" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.17" length="0.24"/></geometry>
    </collision>
    <collision name="elbow_capsule_end_0">
      <origin xyz="-0.06 0.035 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.17"/></geometry>
    </collision>
    <collision name="elbow_capsule_end_1">
      <origin xyz="0.18 0.035 -0.02" rpy="0 0 0"/>
      <geometry><sphere radius="0.17"/></geometry>
    </collision>
  </link>

  <link name="link_4">
    <inertial>
      <origin xyz="0.179 -0.001 0.000" rpy="0 0 0"/>
      <mass value="12.0"/>
      <inertia ixx="0.020" ixy="0.0015" ixz="0" iyy="0.110" iyz="0" izz="0.114"/>
    </inertial>
    <!-- box: the ROS-I link_4 mesh bounds (x 0.014..0.355, y +-0.063, z +-0.056) cut at the J5
         axis (x = 0.300). The part beyond the axis is the J5 housing; it is round about J5 (it
         ends 0.055 m past the axis and spans z +-0.056), so it is carried on link_5 as a capsule
         along J5: the same points whatever J5 is. irb1600.md's single capsule (0.06..0.31,
         r 0.075) would reach 0.385 m from J4, past the shield's back face (0.365 m), and make
         the shield uncheckable against the forearm. -->
    <collision name="forearm_box">
      <origin xyz="0.157 0 0" rpy="0 0 0"/>
      <geometry><box size="0.286 0.126 0.112"/></geometry>
    </collision>
  </link>

  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0047" ixy="0" ixz="0" iyy="0.0040" iyz="0" izz="0.0047"/>
    </inertial>
    <!-- capsule (0, -0.007, 0) to (0, 0.007, 0), radius 0.056: the J5 housing about the J5 axis
         (y +-0.063 with its ends), containing irb1600.md's wrist sphere (r 0.045) -->
    <collision name="wrist_capsule">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.056" length="0.014"/></geometry>
    </collision>
    <collision name="wrist_capsule_end_0">
      <origin xyz="0 -0.007 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.056"/></geometry>
    </collision>
    <collision name="wrist_capsule_end_1">
      <origin xyz="0 0.007 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.056"/></geometry>
    </collision>
  </link>

  <link name="link_6">
    <inertial>
      <origin xyz="-0.02 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00016" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00025"/>
    </inertial>
    <!-- capsule (-0.04, 0, 0) to (-0.005, 0, 0), radius 0.027 -->
    <collision name="flange_capsule">
      <origin xyz="-0.0225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.027" length="0.035"/></geometry>
    </collision>
    <collision name="flange_capsule_end_0">
      <origin xyz="-0.04 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.027"/></geometry>
    </collision>
    <collision name="flange_capsule_end_1">
      <origin xyz="-0.005 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.027"/></geometry>
    </collision>
  </link>

  <link name="flange"/>
  <link name="tool0"/>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="2.618" effort="900"/>
  </joint>

  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.150 0 0.4865" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0995" upper="1.9198" velocity="2.7925" effort="900"/>
  </joint>

  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.475" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-4.1015" upper="0.9599" velocity="2.967" effort="400"/>
  </joint>

  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.300 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.4906" upper="3.4906" velocity="5.585" effort="60"/>
  </joint>

  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.300 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0071" upper="2.0071" velocity="6.9813" effort="60"/>
  </joint>

  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.065 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.9813" upper="6.9813" velocity="7.854" effort="30"/>
  </joint>

  <joint name="link_6-flange" type="fixed">
    <parent link="link_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- tool0 z points out of the flange -->
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>

</robot>
