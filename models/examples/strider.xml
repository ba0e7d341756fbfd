<!-- Strider: a home-built 0.45 m, 2.8 kg biped (18 servos: 6 per leg, 3 per arm, a fixed head),
     the example robot of `gaitstudio models import` (README "Bring your own robot").
     Written for gaitstudio; licensed as gaitstudio itself. Some body frames are turned (the
     thighs and shanks by 90 degrees about z) and some bodies have visual geoms only, as real
     source models have; the importer brings all of it into the table's conventions. -->
<mujoco model="strider">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <joint damping="0.4" armature="0.002" frictionloss="0.02"/>
    <geom rgba="0.6 0.6 0.65 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.05"/>
    <body name="torso" pos="0 0 0.3">
      <freejoint name="root"/>
      <geom type="box" size="0.05 0.07 0.075" pos="0 0 0.085" rgba="0.2 0.35 0.6 1"/>
      <inertial pos="0 0 0.08" mass="0.9" diaginertia="4.5e-3 3.3e-3 2.2e-3"/>
      <body name="head" pos="0 0 0.16">
        <geom type="sphere" size="0.035" pos="0 0 0.035" rgba="0.2 0.35 0.6 1"/>
        <inertial pos="0 0 0.035" mass="0.12" diaginertia="6e-5 6e-5 6e-5"/>
      </body>
      <body name="l_hip_yaw_link" pos="0 0.045 -0.02">
        <joint name="l_hip_yaw" axis="0 0 1" range="-0.7854 0.7854"/>
        <geom type="cylinder" size="0.018 0.01" pos="0 0 -0.01" rgba="0.3 0.3 0.35 1"/>
        <inertial pos="0 0 -0.01" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <body name="l_hip_roll_link" pos="0 0 -0.025">
          <joint name="l_hip_roll" axis="1 0 0" range="-0.35 0.6"/>
          <geom type="box" size="0.02 0.02 0.02" pos="0 0 -0.015" rgba="0.3 0.3 0.35 1"/>
          <inertial pos="0 0 -0.015" mass="0.08" diaginertia="2e-5 2e-5 2e-5"/>
          <!-- the thigh's frame is turned 90 degrees about z (axes given in it) -->
          <body name="l_thigh" pos="0 0 -0.035" quat="0.70710678118654757 0 0 0.70710678118654757">
            <joint name="l_hip_pitch" axis="1 0 0" range="-1.6 0.8"/>
            <geom type="capsule" fromto="0 0 -0.01 0 0 -0.11" size="0.022" rgba="0.85 0.55 0.15 1"/>
            <inertial pos="0 0 -0.06" mass="0.20" diaginertia="2.6e-4 2.6e-4 5e-5"/>
            <body name="l_shank" pos="0 0 -0.12">
              <joint name="l_knee" axis="1 0 0" range="0 2.3"/>
              <geom type="capsule" fromto="0 0 -0.01 0 0 -0.11" size="0.02" rgba="0.85 0.55 0.15 1"/>
              <inertial pos="0 0 -0.055" mass="0.18" diaginertia="2.2e-4 2.2e-4 4e-5"/>
              <body name="l_ankle_link" pos="0 0 -0.12" quat="0.70710678118654757 0 0 -0.70710678118654757">
                <joint name="l_ankle_pitch" axis="0 1 0" range="-1.2 1.2"/>
                <geom type="sphere" size="0.015" rgba="0.3 0.3 0.35 1"/>
                <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
                <body name="l_foot" pos="0 0 -0.01">
                  <joint name="l_ankle_roll" axis="1 0 0" range="-0.5 0.35"/>
                  <geom name="l_sole" type="box" size="0.065 0.038 0.006" pos="0.012 0.006 -0.024" rgba="0.2 0.2 0.25 1"/>
                  <geom type="box" size="0.03 0.02 0.008" pos="0 0 -0.01" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.35 1"/>
                  <inertial pos="0.01 0.005 -0.02" mass="0.12" diaginertia="6e-5 1.5e-4 1.9e-4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="r_hip_yaw_link" pos="0 -0.045 -0.02">
        <joint name="r_hip_yaw" axis="0 0 1" range="-0.7854 0.7854"/>
        <geom type="cylinder" size="0.018 0.01" pos="0 0 -0.01" rgba="0.3 0.3 0.35 1"/>
        <inertial pos="0 0 -0.01" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
        <body name="r_hip_roll_link" pos="0 0 -0.025">
          <joint name="r_hip_roll" axis="1 0 0" range="-0.6 0.35"/>
          <geom type="box" size="0.02 0.02 0.02" pos="0 0 -0.015" rgba="0.3 0.3 0.35 1"/>
          <inertial pos="0 0 -0.015" mass="0.08" diaginertia="2e-5 2e-5 2e-5"/>
          <!-- the thigh's frame is turned 90 degrees about z (axes given in it) -->
          <body name="r_thigh" pos="0 0 -0.035" quat="0.70710678118654757 0 0 0.70710678118654757">
            <joint name="r_hip_pitch" axis="1 0 0" range="-1.6 0.8"/>
            <geom type="capsule" fromto="0 0 -0.01 0 0 -0.11" size="0.022" rgba="0.85 0.55 0.15 1"/>
            <inertial pos="0 0 -0.06" mass="0.20" diaginertia="2.6e-4 2.6e-4 5e-5"/>
            <body name="r_shank" pos="0 0 -0.12">
              <joint name="r_knee" axis="1 0 0" range="0 2.3"/>
              <geom type="capsule" fromto="0 0 -0.01 0 0 -0.11" size="0.02" rgba="0.85 0.55 0.15 1"/>
              <inertial pos="0 0 -0.055" mass="0.18" diaginertia="2.2e-4 2.2e-4 4e-5"/>
              <body name="r_ankle_link" pos="0 0 -0.12" quat="0.70710678118654757 0 0 -0.70710678118654757">
                <joint name="r_ankle_pitch" axis="0 1 0" range="-1.2 1.2"/>
                <geom type="sphere" size="0.015" rgba="0.3 0.3 0.35 1"/>
                <inertial pos="0 0 0" mass="0.05" diaginertia="5e-6 5e-6 5e-6"/>
                <body name="r_foot" pos="0 0 -0.01">
                  <joint name="r_ankle_roll" axis="1 0 0" range="-0.35 0.5"/>
                  <geom name="r_sole" type="box" size="0.065 0.038 0.006" pos="0.012 -0.006 -0.024" rgba="0.2 0.2 0.25 1"/>
                  <geom type="box" size="0.03 0.02 0.008" pos="0 0 -0.01" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.35 1"/>
                  <inertial pos="0.01 -0.005 -0.02" mass="0.12" diaginertia="6e-5 1.5e-4 1.9e-4"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="l_shoulder_link" pos="0 0.075 0.12">
        <joint name="l_shoulder_pitch" axis="0 1 0" range="-3.0 1.0"/>
        <geom type="cylinder" size="0.015 0.01" pos="0 0.010 0" euler="1.5707963267948966 0 0" contype="0" conaffinity="0" group="2"/>
        <inertial pos="0 0.010 0" mass="0.04" diaginertia="6e-6 6e-6 6e-6"/>
        <body name="l_upper_arm" pos="0 0.022 0">
          <joint name="l_shoulder_roll" axis="1 0 0" range="-0.2 2.8"/>
          <!-- visual only: the importer fits a collision box to it -->
          <geom type="capsule" fromto="0 0 -0.005 0 0 -0.085" size="0.016" contype="0" conaffinity="0" group="2" rgba="0.85 0.55 0.15 1"/>
          <inertial pos="0 0 -0.045" mass="0.10" diaginertia="7e-5 7e-5 1.3e-5"/>
          <body name="l_forearm" pos="0 0 -0.095">
            <joint name="l_elbow" axis="0 1 0" range="-2.2 0"/>
            <geom type="capsule" fromto="0 0 -0.005 0 0 -0.09" size="0.014" contype="0" conaffinity="0" group="2" rgba="0.85 0.55 0.15 1"/>
            <inertial pos="0 0 -0.045" mass="0.08" diaginertia="6e-5 6e-5 8e-6"/>
          </body>
        </body>
      </body>
      <body name="r_shoulder_link" pos="0 -0.075 0.12">
        <joint name="r_shoulder_pitch" axis="0 1 0" range="-3.0 1.0"/>
        <geom type="cylinder" size="0.015 0.01" pos="0 -0.010 0" euler="1.5707963267948966 0 0" contype="0" conaffinity="0" group="2"/>
        <inertial pos="0 -0.010 0" mass="0.04" diaginertia="6e-6 6e-6 6e-6"/>
        <body name="r_upper_arm" pos="0 -0.022 0">
          <joint name="r_shoulder_roll" axis="1 0 0" range="-2.8 0.2"/>
          <!-- visual only: the importer fits a collision box to it -->
          <geom type="capsule" fromto="0 0 -0.005 0 0 -0.085" size="0.016" contype="0" conaffinity="0" group="2" rgba="0.85 0.55 0.15 1"/>
          <inertial pos="0 0 -0.045" mass="0.10" diaginertia="7e-5 7e-5 1.3e-5"/>
          <body name="r_forearm" pos="0 0 -0.095">
            <joint name="r_elbow" axis="0 1 0" range="-2.2 0"/>
            <geom type="capsule" fromto="0 0 -0.005 0 0 -0.09" size="0.014" contype="0" conaffinity="0" group="2" rgba="0.85 0.55 0.15 1"/>
            <inertial pos="0 0 -0.045" mass="0.08" diaginertia="6e-5 6e-5 8e-6"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="l_hip_yaw" joint="l_hip_yaw" kp="60" forcerange="-4 4"/>
    <position name="l_hip_roll" joint="l_hip_roll" kp="60" forcerange="-4 4"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" kp="60" forcerange="-4 4"/>
    <position name="l_knee" joint="l_knee" kp="60" forcerange="-4 4"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" kp="60" forcerange="-4 4"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" kp="60" forcerange="-4 4"/>
    <position name="r_hip_yaw" joint="r_hip_yaw" kp="60" forcerange="-4 4"/>
    <position name="r_hip_roll" joint="r_hip_roll" kp="60" forcerange="-4 4"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" kp="60" forcerange="-4 4"/>
    <position name="r_knee" joint="r_knee" kp="60" forcerange="-4 4"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" kp="60" forcerange="-4 4"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" kp="60" forcerange="-4 4"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" kp="60" forcerange="-4 4"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" kp="60" forcerange="-4 4"/>
    <position name="l_elbow" joint="l_elbow" kp="60" forcerange="-4 4"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" kp="60" forcerange="-4 4"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" kp="60" forcerange="-4 4"/>
    <position name="r_elbow" joint="r_elbow" kp="60" forcerange="-4 4"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 0 0.3 1 0 0 0 0 0 -0.45 0.9 -0.45 0 0 0 -0.45 0.9 -0.45 0 0 0 0 0 0 0" ctrl="0 0 -0.45 0.9 -0.45 0 0 0 -0.45 0.9 -0.45 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
