<?xml version="1.0" encoding="utf-8"?>
<!-- h2r RLBench-style CloseLaptopLid: a laptop base with its screen on a hinge along the base's far edge.
     Object frame: origin at the centre of the base's footprint, +x away from the robot, hinge axis +y.
     Joint angle 0 = closed; the screen starts at the upper limit (110 degrees), leaning back. -->
<mujoco model="h2r_laptop">
  <compiler angle="radian"/>
  <asset>
    <material name="laptop_body" rgba="0.62 0.64 0.68 1" specular="0.5" shininess="0.5"/>
    <material name="laptop_keys" rgba="0.12 0.12 0.14 1" specular="0.2" shininess="0.2"/>
    <material name="laptop_screen" rgba="0.05 0.08 0.16 1" specular="0.8" shininess="0.8"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="base" type="box" size="0.08 0.11 0.008" pos="0 0 0.008" material="laptop_body" group="0"/>
        <geom name="keyboard" type="box" size="0.045 0.09 0.0005" pos="-0.005 0 0.0165" material="laptop_keys" group="0"/>
        <body name="screen" pos="0.08 0 0.02">
          <joint name="hinge" type="hinge" axis="0 1 0" range="0 1.92" limited="true" damping="0.02" frictionloss="0.3" armature="0.001"/>
          <geom name="lid_plate" type="box" size="0.075 0.11 0.004" pos="-0.075 0 0" material="laptop_body" group="0"/>
          <geom name="display" type="box" size="0.066 0.1 0.0005" pos="-0.077 0 -0.0045" material="laptop_screen" group="0"/>
          <geom name="lid_tab" friction="0.3 0.005 0.0001" type="cylinder" size="0.007 0.022" pos="-0.14 0.132 0" quat="0.7071068 0.7071068 0 0" material="laptop_keys" group="0"/>
          <site name="tab" pos="-0.14 0.132 0" size="0.004" rgba="0 0 0 0"/>
        </body>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.02" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.09 0.13 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
