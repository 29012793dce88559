<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: an open box, outside 0.16 x 0.22 x 0.07 m, walls 0.006 m. Fixed in place (no joint); the env sets its pose per reset.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_blue_box">
  <asset>
    <material name="h2r_blue_box" rgba="0.2 0.35 0.9 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="bottom" type="box" size="0.08 0.11 0.003" pos="0 0 0.003" material="h2r_blue_box" group="0"/>
        <geom name="wall_front" type="box" size="0.003 0.11 0.035" pos="-0.077 0 0.035" material="h2r_blue_box" group="0"/>
        <geom name="wall_back" type="box" size="0.003 0.11 0.035" pos="0.077 0 0.035" material="h2r_blue_box" group="0"/>
        <geom name="wall_left" type="box" size="0.08 0.003 0.035" pos="0 0.107 0.035" material="h2r_blue_box" group="0"/>
        <geom name="wall_right" type="box" size="0.08 0.003 0.035" pos="0 -0.107 0.035" material="h2r_blue_box" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.07" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.08 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
