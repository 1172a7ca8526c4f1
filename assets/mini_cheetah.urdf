<?xml version="1.0"?>
<!--
  Mini-Cheetah-like quadruped for rhyloc, written from the public Mini Cheetah figures
  (MIT Cheetah-Software, MiniCheetah.h) and the paper's 10.5 kg robot.
  Frames: x forward, y left, z up. Legs FR, FL, RR, RL; joints per leg ab/ad (about x),
  hip and knee (about -y, so that q_ref = (0, -0.8, 1.6) stands with the knees pointing
  backwards). Trunk: Cheetah-Software's 3.3 kg body plus 2.248 kg of electronics and battery
  (inertia scaled by the same factor, 1.681) so that the robot weighs 10.5 kg in all.
  Shank inertia: a rod along z (ixx = iyy = 248e-6, izz = 6e-6 kg m^2).
  Thigh inertia: Cheetah-Software's diagonal (1983, 2103, 408)e-6 kg m^2 without its products
  of inertia (ixy 245e-6, ixz 13e-6, iyz 1.5e-6): with them the principal moments are
  (408, 1791, 2295)e-6, and 408 + 1791 < 2295 breaks the triangle inequality, which no real
  body does (MuJoCo refuses it, rhyloc's loader too). The diagonal alone is a valid body and
  is what MuJoCo's users of this robot run.
  Rotor inertia is not in this file: it acts in joint space (the simulator's armature).
  Collision: primitives only. Feet are spheres of radius 0.02 m on fixed joints.
-->
<robot name="mini_cheetah">
  <link name="trunk">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5.548"/>
      <inertia ixx="0.018919" ixy="0" ixz="0" iyy="0.060864" iyz="0" izz="0.071741"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.38 0.098 0.10"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.40 0.12 0.10"/></geometry></collision>
  </link>

  <!-- FR leg -->
  <joint name="FR_abad_joint" type="revolute">
    <origin xyz="0.19 -0.049 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="FR_abad"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="18" velocity="10.6"/>
  </joint>
  <link name="FR_abad">
    <inertial>
      <origin xyz="0 -0.036 0" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.000381" ixy="-5.8e-05" ixz="0.00000045" iyy="0.000560" iyz="-9.5e-07" izz="0.000444"/>
    </inertial>
    <visual><origin xyz="0 -0.031 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.062"/></geometry></visual>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0 -0.062 0" rpy="0 0 0"/>
    <parent link="FR_abad"/><child link="FR_thigh"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="1.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="0 -0.016 -0.02" rpy="0 0 0"/>
      <mass value="0.634"/>
      <inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="0.000408"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></collision>
  </link>
  <joint name="FR_knee_joint" type="revolute">
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <parent link="FR_thigh"/><child link="FR_shank"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.3" upper="2.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="FR_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.064"/>
      <inertia ixx="0.000248" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="0.000006"/>
    </inertial>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></collision>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <parent link="FR_shank"/><child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- FL leg -->
  <joint name="FL_abad_joint" type="revolute">
    <origin xyz="0.19 0.049 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="FL_abad"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="18" velocity="10.6"/>
  </joint>
  <link name="FL_abad">
    <inertial>
      <origin xyz="0 0.036 0" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.000381" ixy="5.8e-05" ixz="0.00000045" iyy="0.000560" iyz="9.5e-07" izz="0.000444"/>
    </inertial>
    <visual><origin xyz="0 0.031 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.062"/></geometry></visual>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0 0.062 0" rpy="0 0 0"/>
    <parent link="FL_abad"/><child link="FL_thigh"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="1.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="0 0.016 -0.02" rpy="0 0 0"/>
      <mass value="0.634"/>
      <inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="0.000408"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></collision>
  </link>
  <joint name="FL_knee_joint" type="revolute">
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <parent link="FL_thigh"/><child link="FL_shank"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.3" upper="2.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="FL_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.064"/>
      <inertia ixx="0.000248" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="0.000006"/>
    </inertial>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></collision>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <parent link="FL_shank"/><child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- RR leg -->
  <joint name="RR_abad_joint" type="revolute">
    <origin xyz="-0.19 -0.049 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="RR_abad"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="18" velocity="10.6"/>
  </joint>
  <link name="RR_abad">
    <inertial>
      <origin xyz="0 -0.036 0" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.000381" ixy="-5.8e-05" ixz="0.00000045" iyy="0.000560" iyz="-9.5e-07" izz="0.000444"/>
    </inertial>
    <visual><origin xyz="0 -0.031 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.062"/></geometry></visual>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="0 -0.062 0" rpy="0 0 0"/>
    <parent link="RR_abad"/><child link="RR_thigh"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="1.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="0 -0.016 -0.02" rpy="0 0 0"/>
      <mass value="0.634"/>
      <inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="0.000408"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></collision>
  </link>
  <joint name="RR_knee_joint" type="revolute">
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <parent link="RR_thigh"/><child link="RR_shank"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.3" upper="2.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="RR_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.064"/>
      <inertia ixx="0.000248" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="0.000006"/>
    </inertial>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></collision>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <parent link="RR_shank"/><child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- RL leg -->
  <joint name="RL_abad_joint" type="revolute">
    <origin xyz="-0.19 0.049 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="RL_abad"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="18" velocity="10.6"/>
  </joint>
  <link name="RL_abad">
    <inertial>
      <origin xyz="0 0.036 0" rpy="0 0 0"/>
      <mass value="0.54"/>
      <inertia ixx="0.000381" ixy="5.8e-05" ixz="0.00000045" iyy="0.000560" iyz="9.5e-07" izz="0.000444"/>
    </inertial>
    <visual><origin xyz="0 0.031 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.035" length="0.062"/></geometry></visual>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="0 0.062 0" rpy="0 0 0"/>
    <parent link="RL_abad"/><child link="RL_thigh"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0" upper="1.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="0 0.016 -0.02" rpy="0 0 0"/>
      <mass value="0.634"/>
      <inertia ixx="0.001983" ixy="0" ixz="0" iyy="0.002103" iyz="0" izz="0.000408"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1045" rpy="0 0 0"/><geometry><capsule radius="0.018" length="0.173"/></geometry></collision>
  </link>
  <joint name="RL_knee_joint" type="revolute">
    <origin xyz="0 0 -0.209" rpy="0 0 0"/>
    <parent link="RL_thigh"/><child link="RL_shank"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.3" upper="2.6" effort="18" velocity="10.6"/>
  </joint>
  <link name="RL_shank">
    <inertial>
      <origin xyz="0 0 -0.061" rpy="0 0 0"/>
      <mass value="0.064"/>
      <inertia ixx="0.000248" ixy="0" ixz="0" iyy="0.000248" iyz="0" izz="0.000006"/>
    </inertial>
    <visual><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></visual>
    <collision><origin xyz="0 0 -0.09" rpy="0 0 0"/><geometry><capsule radius="0.01" length="0.16"/></geometry></collision>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.18" rpy="0 0 0"/>
    <parent link="RL_shank"/><child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>
