<?xml version="1.0"?>
<!-- Generated from khr1.toml (variant khr1-21) by `gaitstudio models generate`. Do not edit: edit the table and regenerate. -->
<robot name="khr1-21">
  <link name="trunk">
    <inertial>
      <origin xyz="0.0029 0 0.038" rpy="0 0 0"/>
      <mass value="0.342"/>
      <inertia ixx="0.0006751365" ixy="0" ixz="0" iyy="0.00042465" iyz="0" izz="0.0005297865"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/trunk.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><box size="0.07 0.117 0.1"/></geometry>
    </collision>
  </link>
  <link name="head">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.066"/>
      <inertia ixx="2.75e-05" ixy="0" ixz="0" iyy="2.75e-05" iyz="0" izz="2.75e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/head.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.05"/></geometry>
    </collision>
  </link>
  <link name="left_shoulder">
    <inertial>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="8.66666666667e-07" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="8.66666666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_shoulder.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0.01 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.02 0.03"/></geometry>
    </collision>
  </link>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <mass value="0.029"/>
      <inertia ixx="4.30408333333e-06" ixy="0" ixz="0" iyy="4.96866666667e-06" iyz="0" izz="3.68541666667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_upper_arm.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.034"/></geometry>
    </collision>
  </link>
  <link name="left_elbow_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.22625e-06" ixy="0" ixz="0" iyy="2.22625e-06" iyz="0" izz="1.5625e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_elbow_yaw_link.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.025 0.025 0.034"/></geometry>
    </collision>
  </link>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <mass value="0.044"/>
      <inertia ixx="2.12996666667e-05" ixy="0" ixz="0" iyy="2.18826666667e-05" iyz="0" izz="5.16633333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_forearm.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.028 0.025 0.072"/></geometry>
    </collision>
  </link>
  <link name="right_shoulder">
    <inertial>
      <origin xyz="0 -0.01 0" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="8.66666666667e-07" ixy="0" ixz="0" iyy="1.2e-06" iyz="0" izz="8.66666666667e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_shoulder.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 -0.01 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.02 0.03"/></geometry>
    </collision>
  </link>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <mass value="0.029"/>
      <inertia ixx="4.30408333333e-06" ixy="0" ixz="0" iyy="4.96866666667e-06" iyz="0" izz="3.68541666667e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_upper_arm.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.034"/></geometry>
    </collision>
  </link>
  <link name="right_elbow_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.22625e-06" ixy="0" ixz="0" iyy="2.22625e-06" iyz="0" izz="1.5625e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_elbow_yaw_link.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.017" rpy="0 0 0"/>
      <geometry><box size="0.025 0.025 0.034"/></geometry>
    </collision>
  </link>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <mass value="0.044"/>
      <inertia ixx="2.12996666667e-05" ixy="0" ixz="0" iyy="2.18826666667e-05" iyz="0" izz="5.16633333333e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_forearm.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.028 0.025 0.072"/></geometry>
    </collision>
  </link>
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.66666666667e-06" ixy="0" ixz="0" iyy="1.66666666667e-06" iyz="0" izz="3e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_hip_yaw_link.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </collision>
  </link>
  <link name="left_hip">
    <inertial>
      <origin xyz="0.003 0 -0.022" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.66666666667e-06" ixy="0" ixz="0" iyy="1.66666666667e-06" iyz="0" izz="1.2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_hip.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.003 0 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.04"/></geometry>
    </collision>
  </link>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.0295" rpy="0 0 0"/>
      <mass value="0.071"/>
      <inertia ixx="2.20395833333e-05" ixy="0" ixz="0" iyy="2.20395833333e-05" iyz="0" izz="1.44958333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_thigh.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0295" rpy="0 0 0"/>
      <geometry><box size="0.035 0.035 0.05"/></geometry>
    </collision>
  </link>
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.029" rpy="0 0 0"/>
      <mass value="0.126"/>
      <inertia ixx="3.91125e-05" ixy="0" ixz="0" iyy="3.91125e-05" iyz="0" izz="2.5725e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_shank.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.029" rpy="0 0 0"/>
      <geometry><box size="0.035 0.035 0.05"/></geometry>
    </collision>
  </link>
  <link name="left_ankle">
    <inertial>
      <origin xyz="-0.003 0 -0.022" rpy="0 0 0"/>
      <mass value="0.009"/>
      <inertia ixx="1.647e-06" ixy="0" ixz="0" iyy="1.647e-06" iyz="0" izz="1.35e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_ankle.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.003 0 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.036"/></geometry>
    </collision>
  </link>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.0128 0.01 -0.0131" rpy="0 0 0"/>
      <mass value="0.066"/>
      <inertia ixx="2.080012e-05" ixy="0" ixz="0" iyy="5.533462e-05" iyz="0" izz="7.54655e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/left_foot.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.0128 0.01 -0.0131" rpy="0 0 0"/>
      <geometry><box size="0.1 0.061 0.0078"/></geometry>
    </collision>
  </link>
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.66666666667e-06" ixy="0" ixz="0" iyy="1.66666666667e-06" iyz="0" izz="3e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_hip_yaw_link.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.01"/></geometry>
    </collision>
  </link>
  <link name="right_hip">
    <inertial>
      <origin xyz="0.003 0 -0.022" rpy="0 0 0"/>
      <mass value="0.008"/>
      <inertia ixx="1.66666666667e-06" ixy="0" ixz="0" iyy="1.66666666667e-06" iyz="0" izz="1.2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_hip.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.003 0 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.04"/></geometry>
    </collision>
  </link>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.0295" rpy="0 0 0"/>
      <mass value="0.071"/>
      <inertia ixx="2.20395833333e-05" ixy="0" ixz="0" iyy="2.20395833333e-05" iyz="0" izz="1.44958333333e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_thigh.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0295" rpy="0 0 0"/>
      <geometry><box size="0.035 0.035 0.05"/></geometry>
    </collision>
  </link>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.029" rpy="0 0 0"/>
      <mass value="0.126"/>
      <inertia ixx="3.91125e-05" ixy="0" ixz="0" iyy="3.91125e-05" iyz="0" izz="2.5725e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_shank.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.029" rpy="0 0 0"/>
      <geometry><box size="0.035 0.035 0.05"/></geometry>
    </collision>
  </link>
  <link name="right_ankle">
    <inertial>
      <origin xyz="-0.003 0 -0.022" rpy="0 0 0"/>
      <mass value="0.009"/>
      <inertia ixx="1.647e-06" ixy="0" ixz="0" iyy="1.647e-06" iyz="0" izz="1.35e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_ankle.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="-0.003 0 -0.022" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.036"/></geometry>
    </collision>
  </link>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.0128 -0.01 -0.0131" rpy="0 0 0"/>
      <mass value="0.066"/>
      <inertia ixx="2.080012e-05" ixy="0" ixz="0" iyy="5.533462e-05" iyz="0" izz="7.54655e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/right_foot.stl"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.0128 -0.01 -0.0131" rpy="0 0 0"/>
      <geometry><box size="0.1 0.061 0.0078"/></geometry>
    </collision>
  </link>
  <joint name="head_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="head"/>
    <origin xyz="0.008 0 0.0802" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="trunk"/>
    <child link="left_shoulder"/>
    <origin xyz="0 0.0606 0.08" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.0872664625997" upper="3.05432619099" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0.0217 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="3.05432619099" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_elbow_yaw" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_elbow_yaw_link"/>
    <origin xyz="0 0 -0.025" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_elbow_yaw_link"/>
    <child link="left_forearm"/>
    <origin xyz="0 0 -0.0343" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="trunk"/>
    <child link="right_shoulder"/>
    <origin xyz="0 -0.0606 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.05432619099" upper="0.0872664625997" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 -0.0217 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="3.05432619099" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_elbow_yaw" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_elbow_yaw_link"/>
    <origin xyz="0 0 -0.025" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_elbow_yaw_link"/>
    <child link="right_forearm"/>
    <origin xyz="0 0 -0.0343" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-1.57079632679" upper="1.57079632679" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_hip_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.023 0.024" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398163397" upper="0.785398163397" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523598775598" upper="0.191986217719" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip"/>
    <child link="left_thigh"/>
    <origin xyz="0.0064 0 -0.045" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975512" upper="1.3962634016" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.059" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.65806278939" upper="0" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle"/>
    <origin xyz="0 0 -0.0583" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.308996939" upper="1.0471975512" effort="1" velocity="7.48"/>
  </joint>
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle"/>
    <child link="left_foot"/>
    <origin xyz="-0.0064 0 -0.0442" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523598775598" upper="0.523598775598" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_hip_yaw" type="revolute">
    <parent link="trunk"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.023 0.024" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398163397" upper="0.785398163397" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip"/>
    <origin xyz="0 0 -0.01" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.191986217719" upper="0.523598775598" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip"/>
    <child link="right_thigh"/>
    <origin xyz="0.0064 0 -0.045" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.3962634016" upper="1.0471975512" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.059" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="1.65806278939" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle"/>
    <origin xyz="0 0 -0.0583" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975512" upper="1.308996939" effort="1" velocity="7.48"/>
  </joint>
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle"/>
    <child link="right_foot"/>
    <origin xyz="-0.0064 0 -0.0442" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-0.523598775598" upper="0.523598775598" effort="1" velocity="7.48"/>
  </joint>
  <link name="left_sole"/>
  <joint name="left_sole_fixed" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole"/>
    <origin xyz="0.0128 0.01 -0.017" rpy="0 0 0"/>
  </joint>
  <link name="right_sole"/>
  <joint name="right_sole_fixed" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole"/>
    <origin xyz="0.0128 -0.01 -0.017" rpy="0 0 0"/>
  </joint>
</robot>
