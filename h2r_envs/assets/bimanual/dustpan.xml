<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a dustpan: a 0.12 x 0.10 m floor 1 mm thick, walls at the back and sides, open at +y, a handle tab on the back wall. A free body.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_dustpan">
  <asset>
    <material name="h2r_dustpan" rgba="0.2 0.45 0.8 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="floor" type="box" size="0.06 0.05 0.0005" pos="0 0 0.0005" density="3000" friction="0.6 0.01 0.0001" material="h2r_dustpan" group="0"/>
        <geom name="wall_back" type="box" size="0.06 0.003 0.02" pos="0 -0.053 0.02" density="500" friction="0.6 0.01 0.0001" material="h2r_dustpan" group="0"/>
        <geom name="wall_px" type="box" size="0.003 0.05 0.012" pos="0.063 0 0.012" density="500" friction="0.6 0.01 0.0001" material="h2r_dustpan" group="0"/>
        <geom name="wall_nx" type="box" size="0.003 0.05 0.012" pos="-0.063 0 0.012" density="500" friction="0.6 0.01 0.0001" material="h2r_dustpan" group="0"/>
        <geom name="handle" type="box" size="0.004 0.016 0.03" pos="0 -0.053 0.07" density="500" friction="0.6 0.01 0.0001" material="h2r_dustpan" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.1" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.066 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
