<?xml version="1.0" encoding="utf-8"?>
<!-- h2r RLBench-style CloseBox: an open-topped box with a lid on a hinge along its far edge.
     Object frame: origin at the centre of the box's footprint on the table, +x away from the robot,
     hinge axis +y. Joint angle 0 = closed; the lid starts at the upper limit, lying back. -->
<mujoco model="h2r_box">
  <compiler angle="radian"/>
  <asset>
    <material name="box_wall" rgba="0.55 0.36 0.20 1" specular="0.2" shininess="0.1"/>
    <material name="box_lid" rgba="0.66 0.45 0.26 1" specular="0.2" shininess="0.1"/>
    <material name="box_handle" rgba="0.15 0.15 0.17 1" specular="0.5" shininess="0.4"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="bottom" type="box" size="0.07 0.09 0.004" pos="0 0 0.004" material="box_wall" group="0"/>
        <geom name="wall_front" type="box" size="0.004 0.09 0.04" pos="-0.066 0 0.04" material="box_wall" group="0"/>
        <geom name="wall_back" type="box" size="0.004 0.09 0.04" pos="0.066 0 0.04" material="box_wall" group="0"/>
        <geom name="wall_left" type="box" size="0.062 0.004 0.04" pos="0 0.086 0.04" material="box_wall" group="0"/>
        <geom name="wall_right" type="box" size="0.062 0.004 0.04" pos="0 -0.086 0.04" material="box_wall" group="0"/>
        <body name="lid" pos="0.07 0 0.085">
          <joint name="hinge" type="hinge" axis="0 1 0" range="0 2.75" limited="true" damping="0.02" frictionloss="0.05" armature="0.001"/>
          <geom name="lid_plate" type="box" size="0.07 0.09 0.005" pos="-0.07 0 0" material="box_lid" group="0"/>
          <geom name="lid_knob" type="box" size="0.008 0.02 0.006" pos="-0.125 0 0.011" material="box_handle" group="0"/>
          <!-- the tab an end-effector pushes: a short bar standing out of the lid's left side -->
          <geom name="lid_tab" friction="0.3 0.005 0.0001" type="cylinder" size="0.008 0.025" pos="-0.13 0.115 0" quat="0.7071068 0.7071068 0 0" material="box_handle" group="0"/>
          <site name="tab" pos="-0.13 0.115 0" size="0.004" rgba="0 0 0 0"/>
        </body>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.09" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.11 0.14 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
