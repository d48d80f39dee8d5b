<?xml version="1.0"?>
<!-- iiwa14: expanded from lbr-stack/lbr_fri_ros2_stack@218d723f817c61314988833611effddc5333ca6c (Apache-2.0),
     lbr_description/urdf/iiwa14/iiwa14.xacro, iiwa14_description.xacro and joint_limits.yaml (robot_name "lbr").
     Only the joint chain and the link inertials. See LICENSE.md beside this file. -->
<robot name="iiwa14">
  <link name="lbr_floating_link"/>
  <joint name="lbr_floating_joint" type="fixed">
    <parent link="lbr_floating_link"/>
    <child link="lbr_link_0"/>
  </joint>
  <link name="lbr_link_0">
    <inertial>
      <origin rpy="0 0 0" xyz="-0.012822 0.0 0.071507"/>
      <mass value="7.050378"/>
      <inertia ixx="0.031226" ixy="0.0" ixz="0.000871" iyy="0.039697" iyz="0.0" izz="0.043102"/>
    </inertial>
  </link>
  <joint name="lbr_A1" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 0.0 0.1475"/>
    <parent link="lbr_link_0"/>
    <child link="lbr_link_1"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="200" velocity="1.4835298641951802"/>
  </joint>
  <link name="lbr_link_1">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0 -0.033795 0.132404"/>
      <mass value="5.289529"/>
      <inertia ixx="0.042462" ixy="0.0" ixz="0.0" iyy="0.042838" iyz="0.006341" izz="0.01587"/>
    </inertial>
  </link>
  <joint name="lbr_A2" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 -0.01 0.2125"/>
    <parent link="lbr_link_1"/>
    <child link="lbr_link_2"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="200" velocity="1.4835298641951802"/>
  </joint>
  <link name="lbr_link_2">
    <inertial>
      <origin rpy="0 0 0" xyz="0.000136 0.047548 0.076322"/>
      <mass value="5.688888"/>
      <inertia ixx="0.055182" ixy="-3.3e-05" ixz="5.6e-05" iyy="0.053983" iyz="0.010034" izz="0.016523"/>
    </inertial>
  </link>
  <joint name="lbr_A3" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 0.01 0.228"/>
    <parent link="lbr_link_2"/>
    <child link="lbr_link_3"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="200" velocity="1.7453292519943295"/>
  </joint>
  <link name="lbr_link_3">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0 0.034913 0.123108"/>
      <mass value="3.461245"/>
      <inertia ixx="0.02172" ixy="0.0" ixz="0.0" iyy="0.02073" iyz="-0.003845" izz="0.007701"/>
    </inertial>
  </link>
  <joint name="lbr_A4" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 0.0105 0.192"/>
    <parent link="lbr_link_3"/>
    <child link="lbr_link_4"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="200" velocity="1.3089969389957472"/>
  </joint>
  <link name="lbr_link_4">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0 -0.039793 0.086944"/>
      <mass value="4.122995"/>
      <inertia ixx="0.03241" ixy="0.0" ixz="0.0" iyy="0.030758" iyz="-0.006022" izz="0.009883"/>
    </inertial>
  </link>
  <joint name="lbr_A5" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 -0.0105 0.2075"/>
    <parent link="lbr_link_4"/>
    <child link="lbr_link_5"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="200" velocity="2.2689280275926285"/>
  </joint>
  <link name="lbr_link_5">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0 -0.029824 0.076267"/>
      <mass value="1.563756"/>
      <inertia ixx="0.008677" ixy="0.0" ixz="0.0" iyy="0.007297" iyz="0.002869" izz="0.003935"/>
    </inertial>
  </link>
  <joint name="lbr_A6" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 -0.0707 0.1925"/>
    <parent link="lbr_link_5"/>
    <child link="lbr_link_6"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="200" velocity="2.356194490192345"/>
  </joint>
  <link name="lbr_link_6">
    <inertial>
      <origin rpy="0 0 0" xyz="0.0 0.07102 0.00495"/>
      <mass value="2.457878"/>
      <inertia ixx="0.007227" ixy="0.0" ixz="0.0" iyy="0.006958" iyz="0.000318" izz="0.004734"/>
    </inertial>
  </link>
  <joint name="lbr_A7" type="revolute">
    <origin rpy="0 0 0" xyz="0.0 0.0707 0.091"/>
    <parent link="lbr_link_6"/>
    <child link="lbr_link_7"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0543261909900763" upper="3.0543261909900763" effort="200" velocity="2.356194490192345"/>
  </joint>
  <link name="lbr_link_7">
    <inertial>
      <origin rpy="0 0 0" xyz="3.0000e-06 -2.0000e-06 1.3782e-02"/>
      <mass value="0.265331"/>
      <inertia ixx="0.000175" ixy="0.0" ixz="0.0" iyy="0.000175" iyz="0.0" izz="0.000306"/>
    </inertial>
  </link>
  <joint name="lbr_joint_ee" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.035"/>
    <parent link="lbr_link_7"/>
    <child link="lbr_link_ee"/>
  </joint>
  <link name="lbr_link_ee"/>
</robot>
