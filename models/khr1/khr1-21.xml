<!-- Generated from khr1.toml (variant khr1-21) by `gaitstudio models generate`. Do not edit: edit the table and regenerate. -->
<mujoco model="khr1-21">
  <compiler angle="radian" meshdir="meshes" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="pyramidal"/>
  <default>
    <geom contype="1" conaffinity="0" group="3" solref="0.01 1" friction="1 0.005 0.0001"/>
    <joint damping="0.133689839572" armature="0.0005" frictionloss="0.01" limited="true"/>
  </default>
  <asset>
    <mesh name="head" file="head.stl"/>
    <mesh name="left_ankle" file="left_ankle.stl"/>
    <mesh name="left_elbow_yaw_link" file="left_elbow_yaw_link.stl"/>
    <mesh name="left_foot" file="left_foot.stl"/>
    <mesh name="left_forearm" file="left_forearm.stl"/>
    <mesh name="left_hip" file="left_hip.stl"/>
    <mesh name="left_hip_yaw_link" file="left_hip_yaw_link.stl"/>
    <mesh name="left_shank" file="left_shank.stl"/>
    <mesh name="left_shoulder" file="left_shoulder.stl"/>
    <mesh name="left_thigh" file="left_thigh.stl"/>
    <mesh name="left_upper_arm" file="left_upper_arm.stl"/>
    <mesh name="right_ankle" file="right_ankle.stl"/>
    <mesh name="right_elbow_yaw_link" file="right_elbow_yaw_link.stl"/>
    <mesh name="right_foot" file="right_foot.stl"/>
    <mesh name="right_forearm" file="right_forearm.stl"/>
    <mesh name="right_hip" file="right_hip.stl"/>
    <mesh name="right_hip_yaw_link" file="right_hip_yaw_link.stl"/>
    <mesh name="right_shank" file="right_shank.stl"/>
    <mesh name="right_shoulder" file="right_shoulder.stl"/>
    <mesh name="right_thigh" file="right_thigh.stl"/>
    <mesh name="right_upper_arm" file="right_upper_arm.stl"/>
    <mesh name="trunk" file="trunk.stl"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 2" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="0" conaffinity="1" group="0" rgba="0.8 0.8 0.8 1"/>
    <body name="trunk" pos="0 0 0.205503099">
      <freejoint name="root"/>
      <inertial pos="0.0029 0 0.038" mass="0.342" fullinertia="0.0006751365 0.00042465 0.0005297865 0 0 0"/>
      <geom name="trunk_collision0" type="box" size="0.035 0.0585 0.05" pos="0 0 0.045"/>
      <geom name="trunk_visual0" type="mesh" mesh="trunk" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
      <body name="head" pos="0.008 0 0.0802">
        <joint name="head_yaw" axis="0 0 -1" range="-1.57079632679 1.57079632679"/>
        <inertial pos="0 0 0.032" mass="0.066" fullinertia="2.75e-05 2.75e-05 2.75e-05 0 0 0"/>
        <geom name="head_collision0" type="box" size="0.025 0.025 0.025" pos="0 0 0.032"/>
        <geom name="head_visual0" type="mesh" mesh="head" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
      </body>
      <body name="left_shoulder" pos="0 0.0606 0.08">
        <joint name="left_shoulder_pitch" axis="0 -1 0" range="-0.0872664625997 3.05432619099"/>
        <inertial pos="0 0.01 0" mass="0.008" fullinertia="8.66666666667e-07 1.2e-06 8.66666666667e-07 0 0 0"/>
        <geom name="left_shoulder_collision0" type="box" size="0.015 0.01 0.015" pos="0 0.01 0"/>
        <geom name="left_shoulder_visual0" type="mesh" mesh="left_shoulder" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
        <body name="left_upper_arm" pos="0 0.0217 0">
          <joint name="left_shoulder_roll" axis="1 0 0" range="0 3.05432619099"/>
          <inertial pos="0 0 -0.017" mass="0.029" fullinertia="4.30408333333e-06 4.96866666667e-06 3.68541666667e-06 0 0 0"/>
          <geom name="left_upper_arm_collision0" type="box" size="0.015 0.0125 0.017" pos="0 0 -0.017"/>
          <geom name="left_upper_arm_visual0" type="mesh" mesh="left_upper_arm" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
          <body name="left_elbow_yaw_link" pos="0 0 -0.025">
            <joint name="left_elbow_yaw" axis="0 0 1" range="-1.57079632679 1.57079632679"/>
            <inertial pos="0 0 -0.017" mass="0.015" fullinertia="2.22625e-06 2.22625e-06 1.5625e-06 0 0 0"/>
            <geom name="left_elbow_yaw_link_collision0" type="box" size="0.0125 0.0125 0.017" pos="0 0 -0.017"/>
            <geom name="left_elbow_yaw_link_visual0" type="mesh" mesh="left_elbow_yaw_link" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            <body name="left_forearm" pos="0 0 -0.0343">
              <joint name="left_elbow" axis="1 0 0" range="-1.57079632679 1.57079632679"/>
              <inertial pos="0 0 -0.036" mass="0.044" fullinertia="2.12996666667e-05 2.18826666667e-05 5.16633333333e-06 0 0 0"/>
              <geom name="left_forearm_collision0" type="box" size="0.014 0.0125 0.036" pos="0 0 -0.036"/>
              <geom name="left_forearm_visual0" type="mesh" mesh="left_forearm" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="right_shoulder" pos="0 -0.0606 0.08">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-3.05432619099 0.0872664625997"/>
        <inertial pos="0 -0.01 0" mass="0.008" fullinertia="8.66666666667e-07 1.2e-06 8.66666666667e-07 0 0 0"/>
        <geom name="right_shoulder_collision0" type="box" size="0.015 0.01 0.015" pos="0 -0.01 0"/>
        <geom name="right_shoulder_visual0" type="mesh" mesh="right_shoulder" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
        <body name="right_upper_arm" pos="0 -0.0217 0">
          <joint name="right_shoulder_roll" axis="-1 0 0" range="0 3.05432619099"/>
          <inertial pos="0 0 -0.017" mass="0.029" fullinertia="4.30408333333e-06 4.96866666667e-06 3.68541666667e-06 0 0 0"/>
          <geom name="right_upper_arm_collision0" type="box" size="0.015 0.0125 0.017" pos="0 0 -0.017"/>
          <geom name="right_upper_arm_visual0" type="mesh" mesh="right_upper_arm" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
          <body name="right_elbow_yaw_link" pos="0 0 -0.025">
            <joint name="right_elbow_yaw" axis="0 0 1" range="-1.57079632679 1.57079632679"/>
            <inertial pos="0 0 -0.017" mass="0.015" fullinertia="2.22625e-06 2.22625e-06 1.5625e-06 0 0 0"/>
            <geom name="right_elbow_yaw_link_collision0" type="box" size="0.0125 0.0125 0.017" pos="0 0 -0.017"/>
            <geom name="right_elbow_yaw_link_visual0" type="mesh" mesh="right_elbow_yaw_link" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            <body name="right_forearm" pos="0 0 -0.0343">
              <joint name="right_elbow" axis="-1 0 0" range="-1.57079632679 1.57079632679"/>
              <inertial pos="0 0 -0.036" mass="0.044" fullinertia="2.12996666667e-05 2.18826666667e-05 5.16633333333e-06 0 0 0"/>
              <geom name="right_forearm_collision0" type="box" size="0.014 0.0125 0.036" pos="0 0 -0.036"/>
              <geom name="right_forearm_visual0" type="mesh" mesh="right_forearm" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            </body>
          </body>
        </body>
      </body>
      <body name="left_hip_yaw_link" pos="0 0.023 0.024">
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.785398163397 0.785398163397"/>
        <inertial pos="0 0 -0.005" mass="0.02" fullinertia="1.66666666667e-06 1.66666666667e-06 3e-06 0 0 0"/>
        <geom name="left_hip_yaw_link_collision0" type="box" size="0.015 0.015 0.005" pos="0 0 -0.005"/>
        <geom name="left_hip_yaw_link_visual0" type="mesh" mesh="left_hip_yaw_link" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
        <body name="left_hip" pos="0 0 -0.01">
          <joint name="left_hip_roll" axis="-1 0 0" range="-0.523598775598 0.191986217719"/>
          <inertial pos="0.003 0 -0.022" mass="0.008" fullinertia="1.66666666667e-06 1.66666666667e-06 1.2e-06 0 0 0"/>
          <geom name="left_hip_collision0" type="box" size="0.015 0.015 0.02" pos="0.003 0 -0.022"/>
          <geom name="left_hip_visual0" type="mesh" mesh="left_hip" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
          <body name="left_thigh" pos="0.0064 0 -0.045">
            <joint name="left_hip_pitch" axis="0 -1 0" range="-1.0471975512 1.3962634016"/>
            <inertial pos="0 0 -0.0295" mass="0.071" fullinertia="2.20395833333e-05 2.20395833333e-05 1.44958333333e-05 0 0 0"/>
            <geom name="left_thigh_collision0" type="box" size="0.0175 0.0175 0.025" pos="0 0 -0.0295"/>
            <geom name="left_thigh_visual0" type="mesh" mesh="left_thigh" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            <body name="left_shank" pos="0 0 -0.059">
              <joint name="left_knee" axis="0 -1 0" range="-1.65806278939 0"/>
              <inertial pos="0 0 -0.029" mass="0.126" fullinertia="3.91125e-05 3.91125e-05 2.5725e-05 0 0 0"/>
              <geom name="left_shank_collision0" type="box" size="0.0175 0.0175 0.025" pos="0 0 -0.029"/>
              <geom name="left_shank_visual0" type="mesh" mesh="left_shank" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
              <body name="left_ankle" pos="0 0 -0.0583">
                <joint name="left_ankle_pitch" axis="0 1 0" range="-1.308996939 1.0471975512"/>
                <inertial pos="-0.003 0 -0.022" mass="0.009" fullinertia="1.647e-06 1.647e-06 1.35e-06 0 0 0"/>
                <geom name="left_ankle_collision0" type="box" size="0.015 0.015 0.018" pos="-0.003 0 -0.022"/>
                <geom name="left_ankle_visual0" type="mesh" mesh="left_ankle" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
                <body name="left_foot" pos="-0.0064 0 -0.0442">
                  <joint name="left_ankle_roll" axis="-1 0 0" range="-0.523598775598 0.523598775598"/>
                  <inertial pos="0.0128 0.01 -0.0131" mass="0.066" fullinertia="2.080012e-05 5.533462e-05 7.54655e-05 0 0 0"/>
                  <geom name="left_foot_collision0" type="box" size="0.05 0.0305 0.0039" pos="0.0128 0.01 -0.0131"/>
                  <geom name="left_foot_visual0" type="mesh" mesh="left_foot" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
                  <site name="left_sole" pos="0.0128 0.01 -0.017" size="0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.023 0.024">
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.785398163397 0.785398163397"/>
        <inertial pos="0 0 -0.005" mass="0.02" fullinertia="1.66666666667e-06 1.66666666667e-06 3e-06 0 0 0"/>
        <geom name="right_hip_yaw_link_collision0" type="box" size="0.015 0.015 0.005" pos="0 0 -0.005"/>
        <geom name="right_hip_yaw_link_visual0" type="mesh" mesh="right_hip_yaw_link" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
        <body name="right_hip" pos="0 0 -0.01">
          <joint name="right_hip_roll" axis="-1 0 0" range="-0.191986217719 0.523598775598"/>
          <inertial pos="0.003 0 -0.022" mass="0.008" fullinertia="1.66666666667e-06 1.66666666667e-06 1.2e-06 0 0 0"/>
          <geom name="right_hip_collision0" type="box" size="0.015 0.015 0.02" pos="0.003 0 -0.022"/>
          <geom name="right_hip_visual0" type="mesh" mesh="right_hip" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
          <body name="right_thigh" pos="0.0064 0 -0.045">
            <joint name="right_hip_pitch" axis="0 1 0" range="-1.3962634016 1.0471975512"/>
            <inertial pos="0 0 -0.0295" mass="0.071" fullinertia="2.20395833333e-05 2.20395833333e-05 1.44958333333e-05 0 0 0"/>
            <geom name="right_thigh_collision0" type="box" size="0.0175 0.0175 0.025" pos="0 0 -0.0295"/>
            <geom name="right_thigh_visual0" type="mesh" mesh="right_thigh" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
            <body name="right_shank" pos="0 0 -0.059">
              <joint name="right_knee" axis="0 1 0" range="0 1.65806278939"/>
              <inertial pos="0 0 -0.029" mass="0.126" fullinertia="3.91125e-05 3.91125e-05 2.5725e-05 0 0 0"/>
              <geom name="right_shank_collision0" type="box" size="0.0175 0.0175 0.025" pos="0 0 -0.029"/>
              <geom name="right_shank_visual0" type="mesh" mesh="right_shank" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
              <body name="right_ankle" pos="0 0 -0.0583">
                <joint name="right_ankle_pitch" axis="0 -1 0" range="-1.0471975512 1.308996939"/>
                <inertial pos="-0.003 0 -0.022" mass="0.009" fullinertia="1.647e-06 1.647e-06 1.35e-06 0 0 0"/>
                <geom name="right_ankle_collision0" type="box" size="0.015 0.015 0.018" pos="-0.003 0 -0.022"/>
                <geom name="right_ankle_visual0" type="mesh" mesh="right_ankle" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
                <body name="right_foot" pos="-0.0064 0 -0.0442">
                  <joint name="right_ankle_roll" axis="-1 0 0" range="-0.523598775598 0.523598775598"/>
                  <inertial pos="0.0128 -0.01 -0.0131" mass="0.066" fullinertia="2.080012e-05 5.533462e-05 7.54655e-05 0 0 0"/>
                  <geom name="right_foot_collision0" type="box" size="0.05 0.0305 0.0039" pos="0.0128 -0.01 -0.0131"/>
                  <geom name="right_foot_visual0" type="mesh" mesh="right_foot" pos="0 0 0" contype="0" conaffinity="0" group="2" mass="0" rgba="0.25 0.3 0.4 1"/>
                  <site name="right_sole" pos="0.0128 -0.01 -0.017" size="0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="head_yaw" joint="head_yaw" kp="15" forcerange="-1 1" ctrlrange="-1.57079632679 1.57079632679"/>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" kp="15" forcerange="-1 1" ctrlrange="-0.0872664625997 3.05432619099"/>
    <position name="left_shoulder_roll" joint="left_shoulder_roll" kp="15" forcerange="-1 1" ctrlrange="0 3.05432619099"/>
    <position name="left_elbow_yaw" joint="left_elbow_yaw" kp="15" forcerange="-1 1" ctrlrange="-1.57079632679 1.57079632679"/>
    <position name="left_elbow" joint="left_elbow" kp="15" forcerange="-1 1" ctrlrange="-1.57079632679 1.57079632679"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" kp="15" forcerange="-1 1" ctrlrange="-3.05432619099 0.0872664625997"/>
    <position name="right_shoulder_roll" joint="right_shoulder_roll" kp="15" forcerange="-1 1" ctrlrange="0 3.05432619099"/>
    <position name="right_elbow_yaw" joint="right_elbow_yaw" kp="15" forcerange="-1 1" ctrlrange="-1.57079632679 1.57079632679"/>
    <position name="right_elbow" joint="right_elbow" kp="15" forcerange="-1 1" ctrlrange="-1.57079632679 1.57079632679"/>
    <position name="left_hip_yaw" joint="left_hip_yaw" kp="15" forcerange="-1 1" ctrlrange="-0.785398163397 0.785398163397"/>
    <position name="left_hip_roll" joint="left_hip_roll" kp="15" forcerange="-1 1" ctrlrange="-0.523598775598 0.191986217719"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" kp="15" forcerange="-1 1" ctrlrange="-1.0471975512 1.3962634016"/>
    <position name="left_knee" joint="left_knee" kp="15" forcerange="-1 1" ctrlrange="-1.65806278939 0"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" kp="15" forcerange="-1 1" ctrlrange="-1.308996939 1.0471975512"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" kp="15" forcerange="-1 1" ctrlrange="-0.523598775598 0.523598775598"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" kp="15" forcerange="-1 1" ctrlrange="-0.785398163397 0.785398163397"/>
    <position name="right_hip_roll" joint="right_hip_roll" kp="15" forcerange="-1 1" ctrlrange="-0.191986217719 0.523598775598"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" kp="15" forcerange="-1 1" ctrlrange="-1.3962634016 1.0471975512"/>
    <position name="right_knee" joint="right_knee" kp="15" forcerange="-1 1" ctrlrange="0 1.65806278939"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" kp="15" forcerange="-1 1" ctrlrange="-1.0471975512 1.308996939"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" kp="15" forcerange="-1 1" ctrlrange="-0.523598775598 0.523598775598"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 0.205503099 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0.261799387799 -0.523598775598 -0.261799387799 0 0 0 -0.261799387799 0.523598775598 0.261799387799 0" ctrl="0 0 0 0 0 0 0 0 0 0 0 0.261799387799 -0.523598775598 -0.261799387799 0 0 0 -0.261799387799 0.523598775598 0.261799387799 0"/>
  </keyframe>
</mujoco>
