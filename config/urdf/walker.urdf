<?xml version="1.0"?>
<!-- Generated from dm_control/suite/walker.xml by `cpg_sim urdf` (cpg_gait/walker/urdf.py): do not edit, regenerate. -->
<robot name="walker">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="10.6730374"/>
      <inertia ixx="0.443155803" ixy="0" ixz="0" iyy="0.443155803" iyz="0" izz="0.0254449318"/>
    </inertial>
    <visual name="torso">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.6"/></geometry>
      <material name="torso"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="torso_start">
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="torso"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="torso_end">
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="torso"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <mass value="4.05789051"/>
      <inertia ixx="0.0932987568" ixy="0" ixz="0" iyy="0.0932987568" iyz="0" izz="0.00494146344"/>
    </inertial>
    <visual name="right_thigh">
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.45"/></geometry>
      <material name="right_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_thigh_start">
      <origin xyz="0 0 -0.45" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="right_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_thigh_end">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="right_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="right_leg">
    <inertial>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <mass value="2.7813567"/>
      <inertia ixx="0.0723025402" ixy="0" ixz="0" iyy="0.0723025402" iyz="0" izz="0.00218219215"/>
    </inertial>
    <visual name="right_leg">
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry>
      <material name="right_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_leg_start">
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="right_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_leg_end">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="right_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 1.57079633 0"/>
      <mass value="2.0943951"/>
      <inertia ixx="0.0139408174" ixy="0" ixz="0" iyy="0.0139408174" iyz="0" izz="0.00248709418"/>
    </inertial>
    <visual name="right_foot">
      <origin xyz="0.06 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
      <material name="right_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_foot_start">
      <origin xyz="-0.04 0 -2.22044605e-17" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="right_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="right_foot_end">
      <origin xyz="0.16 0 2.22044605e-17" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="right_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <mass value="4.05789051"/>
      <inertia ixx="0.0932987568" ixy="0" ixz="0" iyy="0.0932987568" iyz="0" izz="0.00494146344"/>
    </inertial>
    <visual name="left_thigh">
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.45"/></geometry>
      <material name="left_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_thigh_start">
      <origin xyz="0 0 -0.45" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="left_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_thigh_end">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="left_thigh"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="left_leg">
    <inertial>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <mass value="2.7813567"/>
      <inertia ixx="0.0723025402" ixy="0" ixz="0" iyy="0.0723025402" iyz="0" izz="0.00218219215"/>
    </inertial>
    <visual name="left_leg">
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry>
      <material name="left_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_leg_start">
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="left_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_leg_end">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="left_leg"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 1.57079633 0"/>
      <mass value="2.0943951"/>
      <inertia ixx="0.0139408174" ixy="0" ixz="0" iyy="0.0139408174" iyz="0" izz="0.00248709418"/>
    </inertial>
    <visual name="left_foot">
      <origin xyz="0.06 0 0" rpy="0 1.57079633 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
      <material name="left_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_foot_start">
      <origin xyz="-0.04 0 -2.22044605e-17" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="left_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
    <visual name="left_foot_end">
      <origin xyz="0.16 0 2.22044605e-17" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="left_foot"><color rgba="0.699999988 0.5 0.300000012 1"/></material>
    </visual>
  </link>
  <joint name="right_hip" type="revolute">
    <parent link="torso"/>
    <child link="right_thigh"/>
    <origin xyz="0 -0.05 -0.3" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.34906585" upper="1.74532925" effort="100" velocity="10.0007366"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_leg"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61799388" upper="0" effort="50" velocity="10.0007366"/>
  </joint>
  <joint name="right_ankle" type="revolute">
    <parent link="right_leg"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.785398163" upper="0.785398163" effort="20" velocity="10.0007366"/>
  </joint>
  <joint name="left_hip" type="revolute">
    <parent link="torso"/>
    <child link="left_thigh"/>
    <origin xyz="0 0.05 -0.3" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.34906585" upper="1.74532925" effort="100" velocity="10.0007366"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_leg"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.61799388" upper="0" effort="50" velocity="10.0007366"/>
  </joint>
  <joint name="left_ankle" type="revolute">
    <parent link="left_leg"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.785398163" upper="0.785398163" effort="20" velocity="10.0007366"/>
  </joint>
</robot>
