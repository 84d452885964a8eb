<!-- Drawer (bopt-gmm). Object frame = the "object" mocap body (the cabinet):
     origin at the handle bar's centre when closed, z up; the drawer opens
     along -x, towards the robot. The handle is a bar 3.8 cm in front of the
     drawer front on two posts: the finger must enter the gap from above and
     pull. End effector and sensors as in hatch.xml. -->
<mujoco model="drawer">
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
    <!-- The scene camera: fixed, 0.65 m from the tags, 25 deg above them and
         25 deg to the drawer's right. -->
    <camera name="sensor_camera" mode="fixed" fovy="45" pos="-0.0443 -0.3455 0.4970"
            xyaxes="0.422618 -0.906308 0.000000 0.383022 0.178606 0.906308"/>
    <body name="object" mocap="true" pos="0.525 0 0.2">
      <!-- Tags facing the robot (-x): the static one on the cabinet front above
           the drawer (its mount overhangs the top), the moving one on the
           drawer front beside the handle. -->
      <geom class="mount" name="tag_mount" pos="0.05 -0.108 0.125" size="0.002 0.042 0.042"/>
      <geom class="tag" name="static_tag" material="static_tag" pos="0.0475 -0.108 0.125" size="0.04 0.04 0.0005"
            xyaxes="0 -1 0 0 0 1"/>
      <geom class="object" name="cabinet" type="box" pos="0.248 0 0" size="0.2 0.2 0.15"/>
      <body name="drawer">
        <joint name="object_joint" type="slide" axis="-1 0 0" range="0 0.3" damping="5" frictionloss="3"/>
        <geom class="object" name="front" type="box" pos="0.043 0 0" size="0.005 0.15 0.08" mass="1"/>
        <geom class="object" name="handle" type="capsule" fromto="0 -0.06 0 0 0.06 0" size="0.008" mass="0.1"/>
        <geom class="object" name="post_left" type="box" pos="0.019 0.06 0" size="0.019 0.006 0.006" mass="0.02"/>
        <geom class="object" name="post_right" type="box" pos="0.019 -0.06 0" size="0.019 0.006 0.006" mass="0.02"/>
        <geom class="tag" name="moving_tag" material="moving_tag" pos="0.0375 -0.108 0" size="0.04 0.04 0.0005"
              xyaxes="0 -1 0 0 0 1"/>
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
    <pair geom1="finger" geom2="cabinet"/>
    <pair geom1="finger" geom2="front"/>
    <pair geom1="finger" geom2="handle"/>
    <pair geom1="finger" geom2="post_left"/>
    <pair geom1="finger" geom2="post_right"/>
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
