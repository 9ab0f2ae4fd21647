<!--
  otsimu MIS scene (issue 17, docs/trocar.md; MuJoCo 2.2.2 MJCF). Driven kinematically: every body
  that moves is a mocap body; set its pose from sim/sensors/mis_motion.hpp (mis_state), then call
  mj_kinematics. No dynamics is stepped.

  World frame = the OTS frame O (x right, y down, z along the viewing axis), so gravity is +y:
  the same frame as the analytic scene. The OTS body sits at the origin.
    ots         frame O: housing, lens sites (baseline 0.200 m), IMU1 site as in models/testbed.xml
    instrument  frame M: the four spheres (NDI 8700339), IMU2 site (testbed.xml's pose and tilt),
                shaft along -z_M, tip site "tip" at (0, 0, -0.300)
    port        the trocar port (a short cannula across the abdominal wall), at c(t)
    wall        a slab of abdominal wall around the port (moves with it)
    hand        the surgeon's hand, an occluder (testbed.xml's geometry), parked far away
  Line of sight is not computed from this model yet: the study uses scheduled occlusion windows.
-->
<mujoco model="otsimu_mis">
  <compiler angle="degree" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 9.80665 0"/>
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
  <worldbody>
    <light name="key" pos="0 -1 0.5" dir="0 1 0.5" diffuse="0.8 0.8 0.8"/>

    <body name="ots" mocap="true" pos="0 0 0">
      <geom name="ots_housing" type="box" pos="0 0 -0.0345" size="0.1365 0.0345 0.0345" material="housing"/>
      <geom name="ots_lens_left" type="cylinder" pos="-0.100 0 -0.001" size="0.014 0.001" material="lens"/>
      <geom name="ots_lens_right" type="cylinder" pos="0.100 0 -0.001" size="0.014 0.001" material="lens"/>
      <site name="lens_left" pos="-0.100 0 0"/>
      <site name="lens_right" pos="0.100 0 0"/>
      <site name="imu1" pos="0.050 -0.020 -0.030" euler="30 -20 45"/>
      <camera name="ots_view" pos="0 0 0" xyaxes="1 0 0 0 -1 0" fovy="40"/>
    </body>

    <body name="instrument" mocap="true" pos="0 -0.05 1.0" xyaxes="0 0 -1 1 0 0">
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

    <body name="port" mocap="true" pos="0 0.15 1.0">
      <geom name="cannula" type="cylinder" size="0.0055 0.015" euler="90 0 0" rgba="0.9 0.9 0.95 0.7" contype="0" conaffinity="0"/>
      <geom name="wall" type="box" size="0.12 0.006 0.12" pos="0 0.008 0" material="tissue" contype="0" conaffinity="0"/>
      <site name="port" pos="0 0 0"/>
    </body>

    <body name="hand" mocap="true" pos="3 3 -3">
      <geom name="palm" type="box" size="0.015 0.045 0.050" material="skin" contype="0" conaffinity="0"/>
      <geom name="fingers" type="box" pos="0 0 0.095" size="0.012 0.042 0.045" material="skin" contype="0" conaffinity="0"/>
      <geom name="thumb" type="capsule" fromto="0 -0.045 0.000 0 -0.085 0.045" size="0.010" material="skin" contype="0" conaffinity="0"/>
      <geom name="forearm" type="capsule" fromto="0 0 -0.050 0.040 0.060 -0.300" size="0.030" material="skin" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
