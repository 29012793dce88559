<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a bowl, inner radius 0.062 m, wall 0.006 m, rim 0.05 m above the table. A free body (robosuite adds the joint).
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_blue_bowl">
  <asset>
    <material name="h2r_blue_bowl" rgba="0.15 0.3 0.85 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base0" type="box" size="0.0458 0.0458 0.003" pos="0 0 0.003" quat="1 0 0 0" density="500" material="h2r_blue_bowl" group="0"/>
        <geom name="base1" type="box" size="0.0458 0.0458 0.003" pos="0 0 0.003" quat="0.923880 0 0 0.382683" density="500" material="h2r_blue_bowl" group="0"/>
        <geom name="wall00" type="box" size="0.003 0.0145 0.025" pos="0.0650 0.0000 0.025" quat="1.000000 0 0 0.000000" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall01" type="box" size="0.003 0.0145 0.025" pos="0.0601 0.0249 0.025" quat="0.980785 0 0 0.195090" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall02" type="box" size="0.003 0.0145 0.025" pos="0.0460 0.0460 0.025" quat="0.923880 0 0 0.382683" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall03" type="box" size="0.003 0.0145 0.025" pos="0.0249 0.0601 0.025" quat="0.831470 0 0 0.555570" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall04" type="box" size="0.003 0.0145 0.025" pos="0.0000 0.0650 0.025" quat="0.707107 0 0 0.707107" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall05" type="box" size="0.003 0.0145 0.025" pos="-0.0249 0.0601 0.025" quat="0.555570 0 0 0.831470" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall06" type="box" size="0.003 0.0145 0.025" pos="-0.0460 0.0460 0.025" quat="0.382683 0 0 0.923880" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall07" type="box" size="0.003 0.0145 0.025" pos="-0.0601 0.0249 0.025" quat="0.195090 0 0 0.980785" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall08" type="box" size="0.003 0.0145 0.025" pos="-0.0650 0.0000 0.025" quat="0.000000 0 0 1.000000" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall09" type="box" size="0.003 0.0145 0.025" pos="-0.0601 -0.0249 0.025" quat="-0.195090 0 0 0.980785" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall10" type="box" size="0.003 0.0145 0.025" pos="-0.0460 -0.0460 0.025" quat="-0.382683 0 0 0.923880" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall11" type="box" size="0.003 0.0145 0.025" pos="-0.0249 -0.0601 0.025" quat="-0.555570 0 0 0.831470" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall12" type="box" size="0.003 0.0145 0.025" pos="-0.0000 -0.0650 0.025" quat="-0.707107 0 0 0.707107" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall13" type="box" size="0.003 0.0145 0.025" pos="0.0249 -0.0601 0.025" quat="-0.831470 0 0 0.555570" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall14" type="box" size="0.003 0.0145 0.025" pos="0.0460 -0.0460 0.025" quat="-0.923880 0 0 0.382683" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
        <geom name="wall15" type="box" size="0.003 0.0145 0.025" pos="0.0601 -0.0249 0.025" quat="-0.980785 0 0 0.195090" density="500" friction="1.2 0.01 0.0001" material="h2r_blue_bowl" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.05" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.068 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
