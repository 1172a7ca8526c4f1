<?xml version="1.0"?>
<!--
  An A1-class quadruped (about 12.5 kg, 33.5 N m and 21 rad/s at every joint), written for
  rhyloc from the published figures of the Unitree A1; no file's text or meshes are copied.
  Kinematics: unitree_ros a1_description (BSD-3-Clause, (c) Unitree Robotics) and legged_gym:
    ab/ad joints at (+-0.183, +-0.047, 0), the thigh joint 0.08505 m outboard of the ab/ad axis,
    thigh 0.2 m, calf 0.2 m, foot sphere of radius 0.02 m.
  Mass properties: the set legged_gym and MuJoCo Menagerie use (trunk 4.713, hip 0.696,
    thigh 1.013, calf 0.166, foot 0.06 kg; 12.45 kg in all), tensors mirrored per side.
  Joint convention: Unitree's. Ab/ad about +x (+-46 deg), thigh and calf about +y: thigh
    -60 .. 240 deg, calf -154.5 .. -52.5 deg, so a bent knee is a negative angle.
  Effort/velocity: 33.5 N m and 21 rad/s on every joint (the A1 specification).
  Collision: primitives (standard URDF): the trunk box, thigh and calf boxes 0.2 m long as
    Unitree's, the foot spheres. The rotor inertia, the PD gains and the standing pose are not a
    URDF's business: they are in assets/robots/a1_class.toml.
-->
<robot name="a1_class">
  <link name="trunk">
    <inertial>
      <origin xyz="0.012731 0.002186 0.000515" rpy="0 0 0"/>
      <mass value="4.713"/>
      <inertia ixx="0.01683993" ixy="8.3902e-05" ixz="0.000597679" iyy="0.056579028" iyz="2.5134e-05" izz="0.064713601"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.267 0.194 0.114"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.267 0.194 0.114"/></geometry></collision>
  </link>

  <!-- FR leg -->
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.183 -0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851" upper="0.802851" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.003311 -0.000635 3.1e-05" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="9.409e-06" ixz="-3.42e-07" iyy="0.00080749" iyz="4.66e-07" izz="0.000552929"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.046" length="0.04"/></geometry></visual>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08505 0" rpy="0 0 0"/>
    <parent link="FR_hip"/><child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="4.18879" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003237 0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="-4.825e-06" ixz="0.000343869" iyy="0.005139339" iyz="-2.2448e-05" izz="0.001367788"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></collision>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FR_thigh"/><child link="FR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.696534" upper="-0.916298" effort="33.5" velocity="21"/>
  </joint>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0.006435 0 -0.107388" rpy="0 0 0"/>
      <mass value="0.166"/>
      <inertia ixx="0.002997972" ixy="0" ixz="-0.000141163" iyy="0.003014022" iyz="0" izz="3.2426e-05"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></collision>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FR_calf"/><child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- FL leg -->
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.183 0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851" upper="0.802851" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.003311 0.000635 3.1e-05" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="-9.409e-06" ixz="-3.42e-07" iyy="0.00080749" iyz="-4.66e-07" izz="0.000552929"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.046" length="0.04"/></geometry></visual>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.08505 0" rpy="0 0 0"/>
    <parent link="FL_hip"/><child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="4.18879" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003237 -0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="4.825e-06" ixz="0.000343869" iyy="0.005139339" iyz="2.2448e-05" izz="0.001367788"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></collision>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FL_thigh"/><child link="FL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.696534" upper="-0.916298" effort="33.5" velocity="21"/>
  </joint>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0.006435 0 -0.107388" rpy="0 0 0"/>
      <mass value="0.166"/>
      <inertia ixx="0.002997972" ixy="0" ixz="-0.000141163" iyy="0.003014022" iyz="0" izz="3.2426e-05"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></collision>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="FL_calf"/><child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- RR leg -->
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.183 -0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851" upper="0.802851" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_hip">
    <inertial>
      <origin xyz="0.003311 -0.000635 3.1e-05" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="-9.409e-06" ixz="3.42e-07" iyy="0.00080749" iyz="4.66e-07" izz="0.000552929"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.046" length="0.04"/></geometry></visual>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08505 0" rpy="0 0 0"/>
    <parent link="RR_hip"/><child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="4.18879" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003237 0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="-4.825e-06" ixz="0.000343869" iyy="0.005139339" iyz="-2.2448e-05" izz="0.001367788"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></collision>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RR_thigh"/><child link="RR_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.696534" upper="-0.916298" effort="33.5" velocity="21"/>
  </joint>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0.006435 0 -0.107388" rpy="0 0 0"/>
      <mass value="0.166"/>
      <inertia ixx="0.002997972" ixy="0" ixz="-0.000141163" iyy="0.003014022" iyz="0" izz="3.2426e-05"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></collision>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RR_calf"/><child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>

  <!-- RL leg -->
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.183 0.047 0" rpy="0 0 0"/>
    <parent link="trunk"/><child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.802851" upper="0.802851" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_hip">
    <inertial>
      <origin xyz="0.003311 0.000635 3.1e-05" rpy="0 0 0"/>
      <mass value="0.696"/>
      <inertia ixx="0.000469246" ixy="9.409e-06" ixz="3.42e-07" iyy="0.00080749" iyz="-4.66e-07" izz="0.000552929"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.046" length="0.04"/></geometry></visual>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.08505 0" rpy="0 0 0"/>
    <parent link="RL_hip"/><child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.047198" upper="4.18879" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003237 -0.022327 -0.027326" rpy="0 0 0"/>
      <mass value="1.013"/>
      <inertia ixx="0.005529065" ixy="4.825e-06" ixz="0.000343869" iyy="0.005139339" iyz="2.2448e-05" izz="0.001367788"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.034 0.0245 0.2"/></geometry></collision>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RL_thigh"/><child link="RL_calf"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.696534" upper="-0.916298" effort="33.5" velocity="21"/>
  </joint>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0.006435 0 -0.107388" rpy="0 0 0"/>
      <mass value="0.166"/>
      <inertia ixx="0.002997972" ixy="0" ixz="-0.000141163" iyy="0.003014022" iyz="0" izz="3.2426e-05"/>
    </inertial>
    <visual><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></visual>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><box size="0.016 0.016 0.2"/></geometry></collision>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <parent link="RL_calf"/><child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>
