<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: a cup, inner radius 0.04 m, wall 0.005 m, rim 0.07 m above the table. A free body.
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="h2r_cup">
  <asset>
    <material name="h2r_cup" rgba="0.9 0.9 0.85 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base0" type="box" size="0.0303 0.0303 0.004" pos="0 0 0.004" quat="1 0 0 0" density="400" material="h2r_cup" group="0"/>
        <geom name="base1" type="box" size="0.0303 0.0303 0.004" pos="0 0 0.004" quat="0.923880 0 0 0.382683" density="400" material="h2r_cup" group="0"/>
        <geom name="wall00" type="box" size="0.0025 0.0100 0.035" pos="0.0425 0.0000 0.035" quat="1.000000 0 0 0.000000" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall01" type="box" size="0.0025 0.0100 0.035" pos="0.0393 0.0163 0.035" quat="0.980785 0 0 0.195090" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall02" type="box" size="0.0025 0.0100 0.035" pos="0.0301 0.0301 0.035" quat="0.923880 0 0 0.382683" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall03" type="box" size="0.0025 0.0100 0.035" pos="0.0163 0.0393 0.035" quat="0.831470 0 0 0.555570" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall04" type="box" size="0.0025 0.0100 0.035" pos="0.0000 0.0425 0.035" quat="0.707107 0 0 0.707107" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall05" type="box" size="0.0025 0.0100 0.035" pos="-0.0163 0.0393 0.035" quat="0.555570 0 0 0.831470" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall06" type="box" size="0.0025 0.0100 0.035" pos="-0.0301 0.0301 0.035" quat="0.382683 0 0 0.923880" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall07" type="box" size="0.0025 0.0100 0.035" pos="-0.0393 0.0163 0.035" quat="0.195090 0 0 0.980785" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall08" type="box" size="0.0025 0.0100 0.035" pos="-0.0425 0.0000 0.035" quat="0.000000 0 0 1.000000" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall09" type="box" size="0.0025 0.0100 0.035" pos="-0.0393 -0.0163 0.035" quat="-0.195090 0 0 0.980785" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall10" type="box" size="0.0025 0.0100 0.035" pos="-0.0301 -0.0301 0.035" quat="-0.382683 0 0 0.923880" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall11" type="box" size="0.0025 0.0100 0.035" pos="-0.0163 -0.0393 0.035" quat="-0.555570 0 0 0.831470" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall12" type="box" size="0.0025 0.0100 0.035" pos="-0.0000 -0.0425 0.035" quat="-0.707107 0 0 0.707107" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall13" type="box" size="0.0025 0.0100 0.035" pos="0.0163 -0.0393 0.035" quat="-0.831470 0 0 0.555570" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall14" type="box" size="0.0025 0.0100 0.035" pos="0.0301 -0.0301 0.035" quat="-0.923880 0 0 0.382683" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
        <geom name="wall15" type="box" size="0.0025 0.0100 0.035" pos="0.0393 -0.0163 0.035" quat="-0.980785 0 0 0.195090" density="400" friction="1.2 0.01 0.0001" material="h2r_cup" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.07" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.045 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
