<?xml version="1.0"?>
<!-- xarm7: expanded from xArm-Developer/xarm_ros2@3654ba7bb2a0e502088251728d07263ea399d4a4 (BSD-3-Clause),
     xarm_description/urdf/xarm7/xarm7.urdf.xacro (prefix "", the macro's default limits, as xarm7_robot_macro.xacro
     uses them with limited false). Only the joint chain and the link inertials. See LICENSE.md beside this file. -->
<robot name="xarm7">
  <link name="link_base">
    <inertial>
      <origin xyz="-0.021131 -0.0016302 0.056488" rpy="0 0 0"/>
      <mass value="0.88556"/>
      <inertia ixx="0.0030595" ixy="0.00012259" ixz="-0.00062705" iyy="0.0037783" iyz="0.00027023" izz="0.0020125"/>
    </inertial>
  </link>
  <link name="link1">
    <inertial>
      <origin xyz="-0.0042142 0.02821 -0.0087788" rpy="0 0 0"/>
      <mass value="0.42603"/>
      <inertia ixx="0.0014243" ixy="3.9946E-05" ixz="4.7078E-06" iyy="0.00123" iyz="-0.00026073" izz="0.00099229"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.267" rpy="0 0 0"/>
    <parent link="link_base"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="50" velocity="3.14"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="-3.3178E-05 -0.12849 0.026337" rpy="0 0 0"/>
      <mass value="0.56095"/>
      <inertia ixx="0.0031915" ixy="3.0892E-06" ixz="2.8729E-06" iyy="0.0017468" iyz="-0.0010241" izz="0.00235"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.059" upper="2.0944" effort="50" velocity="3.14"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.04223 -0.023258 -0.0096674" rpy="0 0 0"/>
      <mass value="0.44463"/>
      <inertia ixx="0.0011454" ixy="0.0001654" ixz="-0.0001951" iyy="0.0010503" iyz="0.00012027" izz="0.0011083"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <origin xyz="0 -0.293 0" rpy="1.5708 0 0"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="30" velocity="3.14"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.067148 -0.10732 0.024479" rpy="0 0 0"/>
      <mass value="0.52387"/>
      <inertia ixx="0.0026033" ixy="0.00053379" ixz="0.00036314" iyy="0.0017649" iyz="-0.00083253" izz="0.0022431"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <origin xyz="0.0525 0 0" rpy="1.5708 0 0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.19198" upper="3.927" effort="30" velocity="3.14"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="-0.00023397 0.036705 -0.080064" rpy="0 0 0"/>
      <mass value="0.18554"/>
      <inertia ixx="0.00099549" ixy="8.9957E-07" ixz="8.5285E-07" iyy="0.0008853" iyz="-0.00025682" izz="0.00035048"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <origin xyz="0.0775 -0.3425 0" rpy="1.5708 0 0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="30" velocity="3.14"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.058911 0.028469 0.0068428" rpy="0 0 0"/>
      <mass value="0.31344"/>
      <inertia ixx="0.00052034" ixy="-0.00014989" ixz="0.00011658" iyy="0.00067968" iyz="6.116E-05" izz="0.00078345"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.69297" upper="3.141592653589793" effort="20" velocity="3.14"/>
  </joint>
  <link name="link7">
    <inertial>
      <origin xyz="-1.5846E-05 -0.0046377 -0.012705" rpy="0 0 0"/>
      <mass value="0.31468"/>
      <inertia ixx="0.00016985" ixy="1.1102E-07" ixz="5.1075E-08" iyy="0.00011924" iyz="-2.1251E-06" izz="0.00026032"/>
    </inertial>
  </link>
  <joint name="joint7" type="revolute">
    <origin xyz="0.076 0.097 0" rpy="-1.5708 0 0"/>
    <parent link="link6"/>
    <child link="link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="20" velocity="3.14"/>
  </joint>
  <link name="link_eef"/>
  <joint name="joint_eef" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link7"/>
    <child link="link_eef"/>
  </joint>
</robot>
