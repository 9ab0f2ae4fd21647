<!--
  otsimu MIS scene (issue 17, docs/trocar.md; MuJoCo 2.2.2 MJCF). Driven kinematically: every body
  that moves is a mocap body; set its pose from sim/sensors/mis_motion.hpp (mis_state), then call
  mj_kinematics. No dynamics is stepped.

  World frame W: z up, gravity -z. The OTS (body "ots", frame O: x right, y down, z along the
  viewing axis, the analytic scene's frame) stands 1.2 m up at W's origin looking along +x_W:
  x_O = -y_W, y_O = -z_W, z_O = x_W (quat 0.5 -0.5 0.5 -0.5). Positions of the scene are given in O
  and placed through the OTS pose (sim/mis_scene.hpp); the port body is turned as the OTS so its
  axes are O's. The default poses below are the scene's nominal pose (marker 200 mm above the port,
  50 mm above the OTS axis, the port 1 m away).
    ots         frame O: housing, lens sites (baseline 0.200 m), IMU1 site as in models/testbed.xml
    marker      the instrument, frame M: the four spheres (NDI 8700339), IMU2 site (testbed.xml's
                pose and tilt), shaft along -z_M, tip site "tip" at (0, 0, -0.300)
    port        the trocar port (a short cannula across the abdominal wall), at c(t)
    wall        a slab of abdominal wall around the port (moves with it)
    hand        the surgeon's other hand, an occluder (testbed.xml's geometry) turned so that its
                palm faces the OTS (palm and fingers across x_O, 0.19 m, and y_O, 0.09 m); parked
                far away until sim/mis_scene.hpp moves it in front of the marker

  The names are those of the testbed binding (sim/testbed.hpp), as in models/handheld.xml, so line
  of sight (Testbed::line_of_sight_mask) and clips (sim/render/) work unchanged: the binding also
  asks for the stage's three hinges, servos and IMU sensors, here on a chain of small bodies
  without geoms, far away, that never move.
-->
<mujoco model="otsimu_mis">
  <compiler angle="degree" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 -9.80665"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <material name="metal" rgba="0.62 0.64 0.67 1" specular="0.6" shininess="0.6"/>
    <material name="anodised" rgba="0.12 0.12 0.14 1" specular="0.4"/>
    <material name="sphere" rgba="0.92 0.92 0.90 1" specular="0.9" shininess="0.9"/>
    <material name="pcb" rgba="0.05 0.35 0.12 1"/>
    <material name="housing" rgba="0.18 0.18 0.20 1"/>
    <material name="lens" rgba="0.05 0.05 0.25 1" specular="1" shininess="1"/>
    <material name="skin" rgba="0.85 0.65 0.55 1"/>
    <material name="tissue" rgba="0.80 0.45 0.45 0.6"/>
  </asset>
  <default>
    <general biastype="affine" forcelimited="true" ctrllimited="false"/>
  </default>
  <worldbody>
    <light name="key" pos="0.5 -0.5 2.5" dir="0.2 0.3 -1" diffuse="0.8 0.8 0.8"/>

    <!-- Unused stage (the testbed binding's joints and servos); no geoms, far away. -->
    <body name="platter" pos="0 0 -10">
      <joint name="stage" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="cradle_outer">
        <joint name="cradle_roll" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        <body name="cradle_inner">
          <joint name="cradle_pitch" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        </body>
      </body>
    </body>

    <body name="ots" mocap="true" pos="0 0 1.2" quat="0.5 -0.5 0.5 -0.5">
      <geom name="ots_housing" type="box" pos="0 0 -0.0345" size="0.1365 0.0345 0.0345" material="housing"/>
      <geom name="ots_lens_left" type="cylinder" pos="-0.100 0 -0.001" size="0.014 0.001" material="lens"/>
      <geom name="ots_lens_right" type="cylinder" pos="0.100 0 -0.001" size="0.014 0.001" material="lens"/>
      <site name="lens_left" pos="-0.100 0 0"/>
      <site name="lens_right" pos="0.100 0 0"/>
      <site name="imu1" pos="0.050 -0.020 -0.030" euler="30 -20 45"/>
      <camera name="ots_view" pos="0 0 0" xyaxes="1 0 0 0 -1 0" fovy="40"/>
    </body>

    <body name="marker" mocap="true" pos="1.0 0 1.25" xyaxes="-1 0 0 0 -1 0">
      <geom name="sphere0" type="sphere" pos="0 0 0" size="0.00575" material="sphere" contype="0" conaffinity="0"/>
      <geom name="sphere1" type="sphere" pos="0 0.02859 0.04102" size="0.00575" material="sphere" contype="0" conaffinity="0"/>
      <geom name="sphere2" type="sphere" pos="0 0 0.088" size="0.00575" material="sphere" contype="0" conaffinity="0"/>
      <geom name="sphere3" type="sphere" pos="0 -0.04432 0.04045" size="0.00575" material="sphere" contype="0" conaffinity="0"/>
      <geom name="marker_body" type="box" pos="-0.010 -0.0075 0.044" size="0.003 0.043 0.049" material="anodised" contype="0" conaffinity="0"/>
      <site name="imu2" pos="-0.020 0.006 0.030" euler="-25 35 50"/>
      <geom name="imu2_board" type="box" pos="-0.020 0.006 0.030" euler="-25 35 50" size="0.012 0.009 0.002" material="pcb" contype="0" conaffinity="0"/>
      <geom name="handle" type="capsule" fromto="0 0 -0.010 0 0 -0.060" size="0.009" material="anodised" contype="0" conaffinity="0"/>
      <geom name="shaft" type="capsule" fromto="0 0 -0.060 0 0 -0.296" size="0.0025" material="metal" contype="0" conaffinity="0"/>
      <site name="tip" pos="0 0 -0.300"/>
    </body>

    <body name="port" mocap="true" pos="1.0 0 1.05" quat="0.5 -0.5 0.5 -0.5">
      <geom name="cannula" type="cylinder" size="0.0055 0.015" euler="90 0 0" rgba="0.9 0.9 0.95 0.7" contype="0" conaffinity="0"/>
      <geom name="wall" type="box" size="0.12 0.006 0.12" pos="0 0.008 0" material="tissue" contype="0" conaffinity="0"/>
      <site name="port" pos="0 0 0"/>
    </body>

    <body name="hand" mocap="true" pos="3 3 -3" quat="0 0 0.70710678 -0.70710678">
      <!-- testbed.xml's hand shifted 45 mm along its fingers: the body's origin is the centre of
           palm and fingers, which sim/mis_scene.cpp holds in front of the marker. -->
      <geom name="palm" type="box" pos="0 0 -0.045" size="0.015 0.045 0.050" material="skin" contype="0" conaffinity="0"/>
      <geom name="fingers" type="box" pos="0 0 0.050" size="0.012 0.042 0.045" material="skin" contype="0" conaffinity="0"/>
      <geom name="thumb" type="capsule" fromto="0 -0.045 -0.045 0 -0.085 0.000" size="0.010" material="skin" contype="0" conaffinity="0"/>
      <geom name="forearm" type="capsule" fromto="0 0 -0.095 0.040 0.060 -0.345" size="0.030" material="skin" contype="0" conaffinity="0"/>
    </body>
  </worldbody>

  <actuator>
    <general name="stage_servo" joint="stage" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
    <general name="cradle_roll_servo" joint="cradle_roll" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
    <general name="cradle_pitch_servo" joint="cradle_pitch" gainprm="1" biasprm="0 -1 0" forcerange="-1 1"/>
  </actuator>

  <sensor>
    <accelerometer name="imu1_accel" site="imu1"/>
    <gyro name="imu1_gyro" site="imu1"/>
    <accelerometer name="imu2_accel" site="imu2"/>
    <gyro name="imu2_gyro" site="imu2"/>
  </sensor>
</mujoco>
