<!-- Sliding hatch (bopt-gmm). Object frame = the "object" mocap body: origin at
     the handle's closed position on the panel's top surface, z up; the panel
     slides along +x. The end effector is a finger (tip = body origin) on three
     world-aligned slide joints driven by position actuators. Gravity is off:
     the arm is gravity-compensated and every object moves horizontally. -->
<mujoco model="hatch">
  <compiler autolimits="true" angle="radian"/>
  <!-- 8 substeps per 30 Hz control step. Only the listed finger/object pairs are
       tested for contact (collision="predefined" skips the broad phase, a fifth of
       the step time): a new geom that the finger should touch needs a <pair>. -->
  <option timestep="0.004166666666666667" gravity="0 0 0" integrator="Euler" iterations="30"
          collision="predefined"/>
  <default>
    <!-- contype/conaffinity only matter if collision="all" is set again: then tool
         geoms collide with object geoms only (1/2 vs 2/1). -->
    <default class="tool">
      <geom contype="1" conaffinity="2" friction="0.1 0.005 0.0001" rgba="0.8 0.3 0.2 1"/>
    </default>
    <default class="object">
      <geom contype="2" conaffinity="1" friction="0.1 0.005 0.0001" rgba="0.6 0.6 0.7 1"/>
    </default>
    <joint armature="0.001"/>
    <!-- The geoms' combined friction (max of both), as dynamic contacts had. -->
    <pair friction="0.1 0.1 0.005 0.0001 0.0001"/>
    <!-- Visual only (the AprilTags of the scene camera and their mounts): in
         no <pair>, contype = conaffinity = 0 and massless, so they take no
         part in the simulation. -->
    <default class="tag">
      <geom type="box" contype="0" conaffinity="0" group="1" mass="0"/>
    </default>
    <default class="mount">
      <geom type="box" contype="0" conaffinity="0" group="1" mass="0" rgba="0.6 0.6 0.7 1"/>
    </default>
  </default>
  <!-- The tags' pixels: placeholders that the scene camera overwrites with the
       configured 10 x 10 tag36h11 images (16 x 16 texels per tag pixel). -->
  <asset>
    <texture name="static_tag" type="2d" builtin="flat" width="160" height="160" rgb1="1 1 1"/>
    <texture name="moving_tag" type="2d" builtin="flat" width="160" height="160" rgb1="1 1 1"/>
    <material name="static_tag" texture="static_tag" specular="0" shininess="0" reflectance="0" emission="0.5"/>
    <material name="moving_tag" texture="moving_tag" specular="0" shininess="0" reflectance="0" emission="0.5"/>
  </asset>
  <worldbody>
    <!-- The scene camera: fixed, 0.75 m from the tags, looking down at 55 deg
         from the robot's left front. -->
    <camera name="sensor_camera" mode="fixed" fovy="45" pos="0.0208 -0.4742 0.8094"
            xyaxes="0.707107 -0.707107 0 0.579228 0.579228 0.573576"/>
    <body name="object" mocap="true" pos="0.325 0 0.2">
      <!-- Tags facing up (+z): the static one on a flange of the frame beside
           the panel, the moving one on the panel behind the handle. -->
      <geom class="mount" name="tag_mount" pos="0 -0.255 -0.02" size="0.06 0.055 0.01"/>
      <geom class="tag" name="static_tag" material="static_tag" pos="0 -0.255 -0.0095" size="0.05 0.05 0.0005"/>
      <geom class="object" name="base" type="box" pos="0.05 0 -0.02" size="0.25 0.2 0.01"/>
      <body name="panel">
        <joint name="object_joint" type="slide" axis="1 0 0" range="0 0.25" damping="5" frictionloss="3"/>
        <geom class="object" name="panel" type="box" pos="-0.05 0 -0.005" size="0.1 0.15 0.005" mass="1"/>
        <geom class="object" name="handle" type="box" pos="0 0 0.04" size="0.01 0.12 0.04" mass="0.2"/>
        <geom class="tag" name="moving_tag" material="moving_tag" pos="-0.098 -0.075 0.0005" size="0.05 0.05 0.0005"/>
      </body>
    </body>
    <body name="ee" pos="0 0 0">
      <joint name="ee_x" type="slide" axis="1 0 0" damping="50"/>
      <joint name="ee_y" type="slide" axis="0 1 0" damping="50"/>
      <joint name="ee_z" type="slide" axis="0 0 1" damping="50"/>
      <inertial pos="0 0 0.1" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
      <body name="finger">
        <geom class="tool" name="finger" type="capsule" fromto="0 0 0.008 0 0 0.08" size="0.008" mass="0.3"/>
        <site name="wrist" pos="0 0 0.08"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair geom1="finger" geom2="base"/>
    <pair geom1="finger" geom2="panel"/>
    <pair geom1="finger" geom2="handle"/>
  </contact>
  <actuator>
    <position name="ee_x" joint="ee_x" kp="1500"/>
    <position name="ee_y" joint="ee_y" kp="1500"/>
    <position name="ee_z" joint="ee_z" kp="1500"/>
  </actuator>
  <sensor>
    <force name="wrist_force" site="wrist"/>
    <torque name="wrist_torque" site="wrist"/>
  </sensor>
</mujoco>
