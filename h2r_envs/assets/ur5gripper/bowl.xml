<?xml version="1.0" encoding="utf-8"?>
<!-- h2r UR5 replicas: a round bowl, 16 wall segments on a circle over a flat base (our MJCF).
     Object frame: origin at the centre of the bowl's footprint on the table. Fixed in place (no joint);
     the env sets its pose per reset. Inner radius 0.068 m, rim 0.054 m above the table. -->
<mujoco model="h2r_bowl">
  <asset>
    <material name="bowl" rgba="0.92 0.92 0.88 1" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base" type="cylinder" size="0.076 0.002" pos="0 0 0.002" material="bowl" group="0"/>
        <geom name="wall00" type="box" size="0.004 0.0161 0.025" pos="0.0720 0.0000 0.029" quat="1.000000 0 0 0.000000" material="bowl" group="0"/>
        <geom name="wall01" type="box" size="0.004 0.0161 0.025" pos="0.0665 0.0276 0.029" quat="0.980785 0 0 0.195090" material="bowl" group="0"/>
        <geom name="wall02" type="box" size="0.004 0.0161 0.025" pos="0.0509 0.0509 0.029" quat="0.923880 0 0 0.382683" material="bowl" group="0"/>
        <geom name="wall03" type="box" size="0.004 0.0161 0.025" pos="0.0276 0.0665 0.029" quat="0.831470 0 0 0.555570" material="bowl" group="0"/>
        <geom name="wall04" type="box" size="0.004 0.0161 0.025" pos="0.0000 0.0720 0.029" quat="0.707107 0 0 0.707107" material="bowl" group="0"/>
        <geom name="wall05" type="box" size="0.004 0.0161 0.025" pos="-0.0276 0.0665 0.029" quat="0.555570 0 0 0.831470" material="bowl" group="0"/>
        <geom name="wall06" type="box" size="0.004 0.0161 0.025" pos="-0.0509 0.0509 0.029" quat="0.382683 0 0 0.923880" material="bowl" group="0"/>
        <geom name="wall07" type="box" size="0.004 0.0161 0.025" pos="-0.0665 0.0276 0.029" quat="0.195090 0 0 0.980785" material="bowl" group="0"/>
        <geom name="wall08" type="box" size="0.004 0.0161 0.025" pos="-0.0720 0.0000 0.029" quat="0.000000 0 0 1.000000" material="bowl" group="0"/>
        <geom name="wall09" type="box" size="0.004 0.0161 0.025" pos="-0.0665 -0.0276 0.029" quat="-0.195090 0 0 0.980785" material="bowl" group="0"/>
        <geom name="wall10" type="box" size="0.004 0.0161 0.025" pos="-0.0509 -0.0509 0.029" quat="-0.382683 0 0 0.923880" material="bowl" group="0"/>
        <geom name="wall11" type="box" size="0.004 0.0161 0.025" pos="-0.0276 -0.0665 0.029" quat="-0.555570 0 0 0.831470" material="bowl" group="0"/>
        <geom name="wall12" type="box" size="0.004 0.0161 0.025" pos="-0.0000 -0.0720 0.029" quat="-0.707107 0 0 0.707107" material="bowl" group="0"/>
        <geom name="wall13" type="box" size="0.004 0.0161 0.025" pos="0.0276 -0.0665 0.029" quat="-0.831470 0 0 0.555570" material="bowl" group="0"/>
        <geom name="wall14" type="box" size="0.004 0.0161 0.025" pos="0.0509 -0.0509 0.029" quat="-0.923880 0 0 0.382683" material="bowl" group="0"/>
        <geom name="wall15" type="box" size="0.004 0.0161 0.025" pos="0.0665 -0.0276 0.029" quat="-0.980785 0 0 0.195090" material="bowl" group="0"/>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.054000000000000006" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.076 0 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
