<?xml version="1.0" encoding="utf-8"?>
<!-- h2r UR5 + LEAP replicas, OpenBox: the UR5 CloseBox box (../ur5gripper/box.xml) with a lip along the lid's
     front edge, 25 mm out over the front wall, for fingers to lift. Joint angle 0 = shut (the start), upper
     limit 1.8 rad: once past upright the lid falls open against its stop. -->
<mujoco model="h2r_ur5leap_box">
  <compiler angle="radian"/>
  <asset>
    <material name="box_wall" rgba="0.62 0.45 0.28 1" specular="0.2" shininess="0.1"/>
    <material name="box_lid" rgba="0.70 0.52 0.33 1" specular="0.2" shininess="0.1"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="bottom" type="box" size="0.096 0.096 0.003" pos="0 0 0.003" material="box_wall" group="0"/>
        <geom name="wall_front" type="box" size="0.003 0.096 0.03" pos="-0.093 0 0.03" material="box_wall" group="0"/>
        <geom name="wall_back" type="box" size="0.003 0.096 0.03" pos="0.093 0 0.03" material="box_wall" group="0"/>
        <geom name="wall_left" type="box" size="0.09 0.003 0.03" pos="0 0.093 0.03" material="box_wall" group="0"/>
        <geom name="wall_right" type="box" size="0.09 0.003 0.03" pos="0 -0.093 0.03" material="box_wall" group="0"/>
        <body name="lid" pos="0.096 0 0.063">
          <joint name="hinge" type="hinge" axis="0 1 0" range="0 1.8" limited="true" damping="0.02" frictionloss="0.01" armature="0.001"/>
          <geom name="lid_plate" type="box" size="0.096 0.096 0.003" pos="-0.096 0 0" material="box_lid" group="0"/>
          <geom name="lid_lip" type="box" size="0.0125 0.06 0.003" pos="-0.2045 0 0" material="box_lid" group="0"/>
          <site name="edge" pos="-0.217 0 0" size="0.004" rgba="0 0 0 0"/>
        </body>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.066" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.136 0.136 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
