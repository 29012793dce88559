<?xml version="1.0" encoding="utf-8"?>
<!-- h2r RLBench-style ToiletSeatDown: a small toilet (bowl, rim, cistern) with a seat lid on a hinge at the
     back of the rim. Object frame: origin at the centre of the bowl's footprint, +x away from the robot
     (towards the cistern), hinge axis +y. Joint angle 0 = seat down; it starts up, leaning back. -->
<mujoco model="h2r_toilet">
  <compiler angle="radian"/>
  <asset>
    <material name="porcelain" rgba="0.93 0.93 0.91 1" specular="0.6" shininess="0.6"/>
    <material name="seat" rgba="0.82 0.83 0.86 1" specular="0.4" shininess="0.4"/>
    <material name="hinge_metal" rgba="0.45 0.45 0.48 1" specular="0.7" shininess="0.6"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="pedestal" type="box" size="0.07 0.06 0.05" pos="0 0 0.05" material="porcelain" group="0"/>
        <geom name="bowl" type="cylinder" size="0.1 0.035" pos="0 0 0.125" material="porcelain" group="0"/>
        <geom name="cistern" type="box" size="0.035 0.1 0.11" pos="0.215 0 0.17" material="porcelain" group="0"/>
        <geom name="cistern_lid" type="box" size="0.04 0.105 0.006" pos="0.215 0 0.286" material="porcelain" group="0"/>
        <body name="seat" pos="0.11 0 0.166">
          <joint name="hinge" type="hinge" axis="0 1 0" range="0 1.85" limited="true" damping="0.03" frictionloss="0.6" armature="0.001"/>
          <geom name="lid_plate" type="box" size="0.1 0.095 0.006" pos="-0.1 0 0" material="seat" group="0"/>
          <geom name="hinge_bar" type="cylinder" size="0.008 0.05" pos="0 0 0" quat="0.7071068 0.7071068 0 0" material="hinge_metal" group="0"/>
          <geom name="lid_tab" friction="0.3 0.005 0.0001" type="cylinder" size="0.008 0.025" pos="-0.19 0.12 0" quat="0.7071068 0.7071068 0 0" material="hinge_metal" group="0"/>
          <site name="tab" pos="-0.19 0.12 0" size="0.004" rgba="0 0 0 0"/>
        </body>
      </body>
      <site name="bottom_site" pos="0 0 0" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 0.3" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="0.25 0.13 0" rgba="0 0 0 0" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
