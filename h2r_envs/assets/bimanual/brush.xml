<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a hand brush: a head 0.14 x 0.024 x 0.024 m, a handle tab 8 cm tall on it. A free body.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_brush">
  <asset>
    <material name="h2r_brush" rgba="0.55 0.35 0.2 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="head" type="box" size="0.07 0.012 0.012" pos="0 0 0.012" density="300" friction="0.8 0.01 0.0001" material="h2r_brush" group="0"/>
        <geom name="handle" type="box" size="0.004 0.016 0.04" pos="0 0 0.064" density="300" friction="0.8 0.01 0.0001" material="h2r_brush" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.104" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.07 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
