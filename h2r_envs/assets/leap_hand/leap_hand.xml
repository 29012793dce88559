<?xml version="1.0" encoding="utf-8"?>
<!-- h2r LEAP hand (right), our MJCF of capsules and boxes from the LEAP hand's published kinematics (every attribute inline:
     robosuite does not merge a gripper's <default> classes):
     16 joints, 4 per finger (index, middle, ring: MCP flexion, MCP side rotation, PIP, DIP; thumb: CMC,
     axial, MCP, IP), the joint ranges of its public description, fingers 45 mm apart. Hand frame: +z
     out of the palm (the approach direction), fingers along +x, thumb on the index side (+y).
     Loaded as a robosuite gripper (h2r_envs.ur5leap.hand.LeapHand); see README.md. -->
<mujoco model="leap_hand">
  <compiler angle="radian"/>
  <worldbody>
    <body name="leap_hand" pos="0 0 0">
      <site name="ft_frame" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 0 0 0" type="sphere" group="1"/>
      <inertial pos="0.01 0 0.012" mass="0.35" diaginertia="0.0004 0.0004 0.0006"/>
      <geom name="mount_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="cylinder" size="0.03 0.004" pos="0 0 0.004"/>

      <geom name="mount_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="cylinder" size="0.03 0.004" pos="0 0 0.004"/>
      <geom name="palm_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="box" size="0.055 0.058 0.012" pos="0.012 0 0.02"/>

      <geom name="palm_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="box" size="0.055 0.058 0.012" pos="0.012 0 0.02"/>
      <body name="eef" pos="0.045 0 0.085" quat="0.707105 0 0 -0.707105">
        <site name="grip_site" pos="0 0 0" size="0.01 0.01 0.01" rgba="1 1 0 0" type="sphere" group="2"/>
        <site name="ee_x" pos="0.1 0 0" size="0.005 .1" quat="0.707105 0 0.707108 0" rgba="1 0 0 0" type="cylinder" group="1"/>
        <site name="ee_y" pos="0 0.1 0" size="0.005 .1" quat="0.707105 0.707108 0 0" rgba="0 1 0 0" type="cylinder" group="1"/>
        <site name="ee_z" pos="0 0 0.1" size="0.005 .1" quat="1 0 0 0" rgba="0 0 1 0" type="cylinder" group="1"/>
        <site name="grip_site_cylinder" pos="0 0 0" size="0.005 10" rgba="0 1 0 0" type="cylinder" group="1"/>
      </body>
        <body name="if_base" pos="0.065 0.045 0.02">
          <joint name="if_mcp" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.314 2.23"/>
          <geom name="if_knuckle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>

          <geom name="if_knuckle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>
          <body name="if_proximal" pos="0.012 0 0">
            <joint name="if_rot" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 0 1" range="-1.047 1.047"/>
            <geom name="if_proximal_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>

            <geom name="if_proximal_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>
            <body name="if_middle" pos="0.038 0 0">
              <joint name="if_pip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.506 1.885"/>
              <geom name="if_middle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>

              <geom name="if_middle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>
              <body name="if_distal" pos="0.036 0 0">
                <joint name="if_dip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.366 2.042"/>
                <geom name="if_distal_col" rgba="0.92 0.92 0.92 1" friction="1.5 0.01 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>

                <geom name="if_distal_vis" rgba="0.92 0.92 0.92 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>
                <site name="if_tip" pos="0.042 0 0" size="0.004" rgba="0 0 0 0"/>
              </body>
            </body>
          </body>
        </body>
        <body name="mf_base" pos="0.065 0.0 0.02">
          <joint name="mf_mcp" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.314 2.23"/>
          <geom name="mf_knuckle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>

          <geom name="mf_knuckle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>
          <body name="mf_proximal" pos="0.012 0 0">
            <joint name="mf_rot" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 0 1" range="-1.047 1.047"/>
            <geom name="mf_proximal_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>

            <geom name="mf_proximal_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>
            <body name="mf_middle" pos="0.038 0 0">
              <joint name="mf_pip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.506 1.885"/>
              <geom name="mf_middle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>

              <geom name="mf_middle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>
              <body name="mf_distal" pos="0.036 0 0">
                <joint name="mf_dip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.366 2.042"/>
                <geom name="mf_distal_col" rgba="0.92 0.92 0.92 1" friction="1.5 0.01 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>

                <geom name="mf_distal_vis" rgba="0.92 0.92 0.92 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>
                <site name="mf_tip" pos="0.042 0 0" size="0.004" rgba="0 0 0 0"/>
              </body>
            </body>
          </body>
        </body>
        <body name="rf_base" pos="0.065 -0.045 0.02">
          <joint name="rf_mcp" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.314 2.23"/>
          <geom name="rf_knuckle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>

          <geom name="rf_knuckle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.012 0 0" size="0.011"/>
          <body name="rf_proximal" pos="0.012 0 0">
            <joint name="rf_rot" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 0 1" range="-1.047 1.047"/>
            <geom name="rf_proximal_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>

            <geom name="rf_proximal_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.038 0 0" size="0.011"/>
            <body name="rf_middle" pos="0.038 0 0">
              <joint name="rf_pip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.506 1.885"/>
              <geom name="rf_middle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>

              <geom name="rf_middle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.036 0 0" size="0.01"/>
              <body name="rf_distal" pos="0.036 0 0">
                <joint name="rf_dip" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 -1 0" range="-0.366 2.042"/>
                <geom name="rf_distal_col" rgba="0.92 0.92 0.92 1" friction="1.5 0.01 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>

                <geom name="rf_distal_vis" rgba="0.92 0.92 0.92 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0.042 0 0" size="0.01"/>
                <site name="rf_tip" pos="0.042 0 0" size="0.004" rgba="0 0 0 0"/>
              </body>
            </body>
          </body>
        </body>
        <body name="th_base" pos="-0.005 0.06 0.025">
          <joint name="th_cmc" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="1 0 0" range="-0.349 2.094"/>
          <geom name="th_base_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0 0 0.015" size="0.011"/>

          <geom name="th_base_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0 0 0.015" size="0.011"/>
          <body name="th_proximal" pos="0 0 0.015">
            <joint name="th_axl" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 1 0" range="-0.349 2.094"/>
            <geom name="th_proximal_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0 0 0.04" size="0.011"/>

            <geom name="th_proximal_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0 0 0.04" size="0.011"/>
            <body name="th_middle" pos="0 0 0.04">
              <joint name="th_mcp" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 1 0" range="-0.47 2.443"/>
              <geom name="th_middle_col" rgba="0.12 0.12 0.13 1" friction="1.0 0.005 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0 0 0.036" size="0.01"/>

              <geom name="th_middle_vis" rgba="0.12 0.12 0.13 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0 0 0.036" size="0.01"/>
              <body name="th_distal" pos="0 0 0.036">
                <joint name="th_ipl" type="hinge" limited="true" damping="0.05" armature="0.002" frictionloss="0.002" axis="0 1 0" range="-1.34 1.88"/>
                <geom name="th_distal_col" rgba="0.92 0.92 0.92 1" friction="1.5 0.01 0.0001" density="700" condim="4" group="0" type="capsule" fromto="0 0 0 0 0 0.042" size="0.01"/>

                <geom name="th_distal_vis" rgba="0.92 0.92 0.92 1" contype="0" conaffinity="0" density="0" group="1" type="capsule" fromto="0 0 0 0 0 0.042" size="0.01"/>
                <site name="th_tip" pos="0 0 0.042" size="0.004" rgba="0 0 0 0"/>
              </body>
            </body>
          </body>
        </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="leap_hand" body2="if_base"/>
    <exclude body1="leap_hand" body2="mf_base"/>
    <exclude body1="leap_hand" body2="rf_base"/>
    <exclude body1="leap_hand" body2="th_base"/>
    <exclude body1="leap_hand" body2="if_proximal"/>
    <exclude body1="leap_hand" body2="mf_proximal"/>
    <exclude body1="leap_hand" body2="rf_proximal"/>
    <exclude body1="leap_hand" body2="th_proximal"/>
    <exclude body1="if_base" body2="mf_base"/>
    <exclude body1="mf_base" body2="rf_base"/>
  </contact>
  <actuator>
    <position name="if_mcp_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="if_mcp" ctrlrange="-0.314 2.23"/>
    <position name="if_rot_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="if_rot" ctrlrange="-1.047 1.047"/>
    <position name="if_pip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="if_pip" ctrlrange="-0.506 1.885"/>
    <position name="if_dip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="if_dip" ctrlrange="-0.366 2.042"/>
    <position name="mf_mcp_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="mf_mcp" ctrlrange="-0.314 2.23"/>
    <position name="mf_rot_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="mf_rot" ctrlrange="-1.047 1.047"/>
    <position name="mf_pip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="mf_pip" ctrlrange="-0.506 1.885"/>
    <position name="mf_dip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="mf_dip" ctrlrange="-0.366 2.042"/>
    <position name="rf_mcp_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="rf_mcp" ctrlrange="-0.314 2.23"/>
    <position name="rf_rot_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="rf_rot" ctrlrange="-1.047 1.047"/>
    <position name="rf_pip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="rf_pip" ctrlrange="-0.506 1.885"/>
    <position name="rf_dip_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="rf_dip" ctrlrange="-0.366 2.042"/>
    <position name="th_cmc_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="th_cmc" ctrlrange="-0.349 2.094"/>
    <position name="th_axl_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="th_axl" ctrlrange="-0.349 2.094"/>
    <position name="th_mcp_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="th_mcp" ctrlrange="-0.47 2.443"/>
    <position name="th_ipl_act" kp="3" ctrllimited="true" forcelimited="true" forcerange="-0.5 0.5" joint="th_ipl" ctrlrange="-1.34 1.88"/>
  </actuator>
  <sensor>
    <force name="force_ee" site="ft_frame"/>
    <torque name="torque_ee" site="ft_frame"/>
  </sensor>
</mujoco>
