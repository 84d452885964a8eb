<!-- Door with a latched lever handle (bopt-gmm). Object frame = the "object"
     mocap body: origin at the door surface level with the handle pivot
     (the door's front face is the plane x = 0, facing -x), z up. The hinge is
     vertical at y = 0.30 and the door opens towards -x (object_joint, rad).
     The lever (handle_joint, rad, sprung) pivots 6 cm in front of the door at
     y = 0 and points towards the hinge; a lip on its outer edge lets the
     finger pull. The latch is not in the model: the adapter holds the hinge
     with a stiff spring (qfrc_applied) while the handle is pressed less than
     half its range and the door is (almost) closed. -->
<mujoco model="door">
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
    <!-- The scene camera: fixed, 0.75 m from the tags, 25 deg above them and
         25 deg towards the hinge (the opening leaf turns towards it). -->
    <camera name="sensor_camera" mode="fixed" fovy="45" pos="-0.0910 0.3673 0.7670"
            xyaxes="-0.422618 -0.906308 0 0.383022 -0.178606 0.906308"/>
    <body name="object" mocap="true" pos="0.525 0 0.2">
      <!-- A lintel over the door carries the static tag; the moving one is on
           the leaf above the lever. Both face the robot (-x) when closed. -->
      <geom class="mount" name="lintel" pos="0.015 0.08 0.32" size="0.015 0.24 0.06"/>
      <geom class="tag" name="static_tag" material="static_tag" pos="-0.0005 0.08 0.32" size="0.05 0.05 0.0005"
            xyaxes="0 -1 0 0 0 1"/>
      <geom class="object" name="jamb" type="box" pos="0.015 -0.135 0" size="0.015 0.025 0.25"/>
      <body name="door" pos="0.01 0.3 0">
        <joint name="object_joint" type="hinge" axis="0 0 -1" range="0 1.6" damping="0.3"/>
        <geom class="object" name="door" type="box" pos="0 -0.2 0" size="0.01 0.2 0.25" mass="1.5"/>
        <geom class="object" name="post" type="box" pos="-0.035 -0.3 0" size="0.025 0.008 0.008" mass="0.02"/>
        <geom class="tag" name="moving_tag" material="moving_tag" pos="-0.0105 -0.22 0.185" size="0.05 0.05 0.0005"
              xyaxes="0 -1 0 0 0 1"/>
        <body name="handle" pos="-0.06 -0.3 0">
          <joint name="handle_joint" type="hinge" axis="-1 0 0" range="0 0.6" stiffness="3" damping="0.05"/>
          <geom class="object" name="lever" type="box" pos="0.01 0.06 0" size="0.015 0.06 0.008" mass="0.05"/>
          <geom class="object" name="lip" type="box" pos="-0.002 0.07 0.016" size="0.003 0.05 0.008" mass="0.01"/>
        </body>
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
    <pair geom1="finger" geom2="jamb"/>
    <pair geom1="finger" geom2="door"/>
    <pair geom1="finger" geom2="post"/>
    <pair geom1="finger" geom2="lever"/>
    <pair geom1="finger" geom2="lip"/>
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
