<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a kitchen scale, 0.14 m square, platform top 0.034 m above the table; the env's touch sensor reads the normal force on the `pad` site. Fixed in place.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_scale">
  <asset>
    <material name="h2r_scale" rgba="0.25 0.25 0.28 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base" type="box" size="0.07 0.07 0.014" pos="0 0 0.014" material="h2r_scale" group="0"/>
        <geom name="platform" type="box" size="0.06 0.06 0.003" pos="0 0 0.031" friction="1.2 0.01 0.0001" material="h2r_scale" group="0"/>
        <site name="pad" type="box" size="0.06 0.06 0.006" pos="0 0 0.034" rgba="0 0 0 0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.034" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.07 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
