<!--
  otsimu hand-held rig (MuJoCo 2.2.2 MJCF), for motion replayed from a recording
  (motion.type: recorded; sim/recorded_truth.hpp). Only kinematics is computed: the marker is a
  mocap body placed at each truth sample, so nothing here is ever integrated.

  World frame W: z up, gravity -z (g0 = 9.80665 m/s^2). The OTS (body "ots", mocap, frame O) sits
  at W's origin with O = W by default: the frame of a recording whose poses are in the tracker's
  own frame with gravity along -z_O, as BROAD's east-north-up frame (scenarios/README.md,
  motion.frame). IMU1 (site "imu1") on the OTS, axes = O's.

  Marker (body "marker", mocap, frame M): the four passive spheres of the NDI 8700339-like layout
  (as models/testbed.xml, sphere0 at M's origin), IMU2 (site "imu2") at M's origin with R_MI2 =
  identity (BROAD: M = I2, the optical pose is already the IMU's), and the instrument tip (site
  "tip") 300 mm along -z_M.

  The names are those of the testbed binding (sim/testbed.hpp), so line of sight, the hand and
  clips work unchanged. The binding also asks for the stage's three hinges and servos: they are
  here on a chain of small bodies without geoms, away from everything, and never move.

  Few geoms on purpose: each one is placed at every kinematics call. No floor: the OTS stands on
  W's origin, and a plane through it would cut every line of sight.
-->
<mujoco model="otsimu_handheld">
  <compiler angle="degree" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.80665" integrator="Euler">
    <flag contact="disable" constraint="disable"/>
  </option>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <material name="anodised" rgba="0.12 0.12 0.14 1" specular="0.4"/>
    <material name="sphere" rgba="0.92 0.92 0.90 1" specular="0.9" shininess="0.9"/>
    <material name="metal" rgba="0.62 0.64 0.67 1" specular="0.6" shininess="0.6"/>
    <material name="housing" rgba="0.18 0.18 0.20 1"/>
    <material name="skin" rgba="0.85 0.66 0.55 1"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" group="0"/>
    <site group="3" size="0.004"/>
    <joint type="hinge" limited="false"/>
    <default class="servo">
      <general biastype="affine" forcelimited="true" ctrllimited="false"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0 0 3" dir="0 0 -1" directional="true" diffuse="0.8 0.8 0.8"/>

    <!-- Unused stage (the testbed binding's joints and servos); no geoms, far away. -->
    <body name="platter" pos="0 0 -10">
      <joint name="stage" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="cradle_outer">
        <joint name="cradle_roll" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        <body name="cradle_inner">
          <joint name="cradle_pitch" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        </body>
      </body>
    </body>

    <!-- Passive marker, frame M, moved along the recording. -->
    <body name="marker" mocap="true" pos="0 0 1">
      <geom name="sphere0" type="sphere" pos="0 0 0" size="0.00575" material="sphere"/>
      <geom name="sphere1" type="sphere" pos="0 0.02859 0.04102" size="0.00575" material="sphere"/>
      <geom name="sphere2" type="sphere" pos="0 0 0.088" size="0.00575" material="sphere"/>
      <geom name="sphere3" type="sphere" pos="0 -0.04432 0.04045" size="0.00575" material="sphere"/>
      <geom name="marker_body" type="box" pos="-0.010 -0.0075 0.044" size="0.003 0.043 0.049" material="anodised"/>
      <site name="imu2" pos="0 0 0"/>
      <geom name="shaft" type="capsule" fromto="-0.006 0 -0.008 0 0 -0.296" size="0.004" material="metal"/>
      <site name="tip" pos="0 0 -0.300"/>
    </body>

    <!-- Optical tracking system, frame O (= W unless the scenario places it). -->
    <body name="ots" mocap="true" pos="0 0 0">
      <geom name="ots_housing" type="box" pos="0 0 -0.0345" size="0.1365 0.0345 0.0345" material="housing"/>
      <site name="lens_left" pos="-0.100 0 0"/>
      <site name="lens_right" pos="0.100 0 0"/>
      <site name="imu1" pos="0.050 -0.020 -0.030"/>
    </body>

    <!-- Occluder: a hand, parked out of the way. Scenarios move it through its mocap pose. -->
    <body name="hand" mocap="true" pos="3 3 -3">
      <geom name="palm" type="box" size="0.015 0.045 0.050" material="skin"/>
      <geom name="fingers" type="box" pos="0 0 0.095" size="0.012 0.042 0.045" material="skin"/>
      <geom name="forearm" type="capsule" fromto="0 0 -0.050 0.040 0.060 -0.300" size="0.030" material="skin"/>
    </body>
  </worldbody>

  <actuator>
    <general name="stage_servo" class="servo" joint="stage" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
    <general name="cradle_roll_servo" class="servo" joint="cradle_roll" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
    <general name="cradle_pitch_servo" class="servo" joint="cradle_pitch" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
  </actuator>

  <sensor>
    <accelerometer name="imu1_accel" site="imu1"/>
    <gyro name="imu1_gyro" site="imu1"/>
    <accelerometer name="imu2_accel" site="imu2"/>
    <gyro name="imu2_gyro" site="imu2"/>
  </sensor>
</mujoco>
