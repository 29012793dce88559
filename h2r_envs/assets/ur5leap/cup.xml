<?xml version="1.0" encoding="utf-8"?>
<!-- h2r UR5 + LEAP replicas, StandCup: a plastic cup (our MJCF: a base disc and 12 wall boxes on a circle).
     Object frame: origin at the cup's centre, +z from its base towards its rim (its "up"); base at z = -0.042,
     rim at +0.048; outer radius 0.038 m. Free joint (robosuite adds it). -->
<mujoco model="h2r_cup">
  <asset>
    <material name="cup" rgba="0.2 0.55 0.85 1" specular="0.4" shininess="0.4"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base" type="cylinder" size="0.038000000000000006 0.004" pos="0 0 -0.042" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall00" type="box" size="0.004 0.0112 0.045" pos="0.0340 0.0000 0.003" quat="1.000000 0 0 0.000000" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall01" type="box" size="0.004 0.0112 0.045" pos="0.0294 0.0170 0.003" quat="0.965926 0 0 0.258819" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall02" type="box" size="0.004 0.0112 0.045" pos="0.0170 0.0294 0.003" quat="0.866025 0 0 0.500000" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall03" type="box" size="0.004 0.0112 0.045" pos="0.0000 0.0340 0.003" quat="0.707107 0 0 0.707107" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall04" type="box" size="0.004 0.0112 0.045" pos="-0.0170 0.0294 0.003" quat="0.500000 0 0 0.866025" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall05" type="box" size="0.004 0.0112 0.045" pos="-0.0294 0.0170 0.003" quat="0.258819 0 0 0.965926" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall06" type="box" size="0.004 0.0112 0.045" pos="-0.0340 0.0000 0.003" quat="0.000000 0 0 1.000000" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall07" type="box" size="0.004 0.0112 0.045" pos="-0.0294 -0.0170 0.003" quat="-0.258819 0 0 0.965926" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall08" type="box" size="0.004 0.0112 0.045" pos="-0.0170 -0.0294 0.003" quat="-0.500000 0 0 0.866025" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall09" type="box" size="0.004 0.0112 0.045" pos="-0.0000 -0.0340 0.003" quat="-0.707107 0 0 0.707107" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall10" type="box" size="0.004 0.0112 0.045" pos="0.0170 -0.0294 0.003" quat="-0.866025 0 0 0.500000" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
        <geom name="wall11" type="box" size="0.004 0.0112 0.045" pos="0.0294 -0.0170 0.003" quat="-0.965926 0 0 0.258819" material="cup" density="600" friction="1.0 0.01 0.0001" condim="4" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 -0.046" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.048" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.038000000000000006 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
