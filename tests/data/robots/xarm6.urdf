<?xml version="1.0"?>
<!-- xarm6: expanded from xArm-Developer/xarm_ros2@3654ba7bb2a0e502088251728d07263ea399d4a4 (BSD-3-Clause),
     xarm_description/urdf/xarm6/xarm6.urdf.xacro (prefix "", the macro's default limits, as xarm6_robot_macro.xacro
     uses them with limited false). Only the joint chain and the link inertials. See LICENSE.md beside this file. -->
<robot name="xarm6">
  <link name="link_base">
    <inertial>
      <origin xyz="0.0 0.0 0.09103" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.00494875" ixy="-3.5E-06" ixz="1.25E-05" iyy="0.00494174" iyz="1.67E-06" izz="0.002219"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="-0.002 0.02692 -0.01332" rpy="0 0 0"/>
      <mass value="2.16"/>
      <inertia ixx="0.00539427" ixy="1.095E-05" ixz="1.635E-06" iyy="0.0048979" iyz="0.000793" izz="0.00311573"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.267" rpy="0 0 0"/>
    <parent link="link_base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="50.0" velocity="3.14"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.03531 -0.21398 0.03386" rpy="0 0 0"/>
      <mass value="1.71"/>
      <inertia ixx="0.0248674" ixy="-0.00430651" ixz="-0.00067797" iyy="0.00485548" iyz="0.00457245" izz="0.02387827"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.059" upper="2.0944" effort="50.0" velocity="3.14"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.06781 0.10749 0.01457" rpy="0 0 0"/>
      <mass value="1.384"/>
      <inertia ixx="0.0053694" ixy="0.0014185" ixz="-0.00092094" iyy="0.0032423" iyz="-0.00169178" izz="0.00501731"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <origin xyz="0.0535 -0.2845 0" rpy="0 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.927" upper="0.19198" effort="32.0" velocity="3.14"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="-0.00021 0.02578 -0.02538" rpy="0 0 0"/>
      <mass value="1.115"/>
      <inertia ixx="0.00439263" ixy="5.028E-05" ixz="1.374E-05" iyy="0.0040077" iyz="0.00045338" izz="0.00110321"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <origin xyz="0.0775 0.3425 0" rpy="-1.5708 0 0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="32.0" velocity="3.14"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.05428 0.01781 0.00543" rpy="0 0 0"/>
      <mass value="1.275"/>
      <inertia ixx="0.001202758" ixy="0.000492428" ixz="-0.00039147" iyy="0.0022876" iyz="-1.235E-04" izz="0.0026866"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.69297" upper="3.141592653589793" effort="32.0" velocity="3.14"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0.00064 -0.00952" rpy="0 0 0"/>
      <mass value="0.1096"/>
      <inertia ixx="4.5293E-05" ixy="0" ixz="0" iyy="4.8111E-05" iyz="0" izz="7.9715E-05"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <origin xyz="0.076 0.097 0" rpy="-1.5708 0 0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="20.0" velocity="3.14"/>
  </joint>
  <link name="link_eef"/>
  <joint name="joint_eef" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link6"/>
    <child link="link_eef"/>
  </joint>
</robot>
