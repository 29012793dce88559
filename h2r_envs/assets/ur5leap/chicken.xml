<?xml version="1.0" encoding="utf-8"?>
<!-- h2r UR5 + LEAP replicas, GraspChicken: a rubber toy chicken (our MJCF, a compound of primitives).
     Object frame: origin between its feet on the table, +x towards its head. Free joint (robosuite adds it). -->
<mujoco model="h2r_chicken">
  <asset>
    <material name="chicken" rgba="0.96 0.82 0.18 1" specular="0.3" shininess="0.3"/>
    <material name="beak" rgba="0.95 0.45 0.08 1"/>
    <material name="comb" rgba="0.85 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="body" type="ellipsoid" size="0.048 0.032 0.034" pos="0 0 0.044" material="chicken" density="250" friction="1.2 0.01 0.0001" condim="4" group="0"/>
        <geom name="head" type="sphere" size="0.022" pos="0.042 0 0.082" material="chicken" density="250" friction="1.2 0.01 0.0001" condim="4" group="0"/>
        <geom name="beak" type="box" size="0.01 0.006 0.005" pos="0.068 0 0.08" material="beak" density="250" group="0"/>
        <geom name="comb" type="box" size="0.012 0.003 0.008" pos="0.038 0 0.106" material="comb" density="250" group="0"/>
        <geom name="tail" type="box" size="0.012 0.02 0.018" pos="-0.052 0 0.066" quat="0.966 0 -0.259 0" material="chicken" density="250" friction="1.2 0.01 0.0001" condim="4" group="0"/>
        <geom name="foot_l" type="cylinder" size="0.009 0.006" pos="0.004 0.014 0.006" material="beak" density="250" friction="1.2 0.01 0.0001" condim="4" group="0"/>
        <geom name="foot_r" type="cylinder" size="0.009 0.006" pos="0.004 -0.014 0.006" material="beak" density="250" friction="1.2 0.01 0.0001" condim="4" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.114" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.07 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
