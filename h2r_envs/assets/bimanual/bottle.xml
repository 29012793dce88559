<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a square sauce bottle, inside 0.05 m across and 0.09 m tall, open at the top, a tab 2 cm above its -y wall to hold it by. A free body.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_bottle">
  <asset>
    <material name="h2r_bottle" rgba="0.75 0.15 0.1 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="bottom" type="box" size="0.03 0.03 0.0025" pos="0 0 0.0025" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
        <geom name="wall_px" type="box" size="0.0025 0.03 0.045" pos="0.0275 0 0.045" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
        <geom name="wall_nx" type="box" size="0.0025 0.03 0.045" pos="-0.0275 0 0.045" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
        <geom name="wall_py" type="box" size="0.03 0.0025 0.045" pos="0 0.0275 0.045" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
        <geom name="wall_ny" type="box" size="0.03 0.0025 0.045" pos="0 -0.0275 0.045" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
        <geom name="tab" type="box" size="0.016 0.004 0.02" pos="0 -0.026 0.108" density="600" friction="1.2 0.01 0.0001" material="h2r_bottle" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.128" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.03 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
