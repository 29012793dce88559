"""Simulated replicas of the paper's UR5e + LEAP hand tasks on robosuite 1.5.1.

Replicas, not the real set-ups (see :mod:`h2r_envs.ur5leap.tasks`). The env is the UR5 gripper
replicas' env (:class:`h2r_envs.ur5gripper.env.UR5GripperEnv`: cameras, observation, seeding, rubric)
with our LEAP hand (:mod:`h2r_envs.ur5leap.hand`) on the arm instead of the Robotiq:

* Actions: 22-D ``[-1, 1]``: robosuite's 6-D OSC pose delta of the arm (up to 5 cm and 0.5 rad per
  20 Hz step), then 16 hand joint targets, each mapped onto its joint's range (index, middle, ring:
  MCP flexion, MCP rotation, PIP, DIP; thumb: CMC, axial, MCP, IP).
* ``agent_pos``: end-effector position (3), quaternion (4, xyzw), the hand's 16 joint positions.
* ``info["subgoals"]``: GraspChicken ``picked_up``, ``placed_in_bowl``; StandCup ``picked_up``,
  ``upright`` (within 15 degrees of vertical, resting, let go); OpenBox ``contact_location_reached``
  (the hand touches the lid), ``lid_open`` (past 1.5 rad, the success).
"""

from __future__ import annotations

from h2r_envs.ur5gripper.env import UR5GripperEnv


class UR5LeapEnv(UR5GripperEnv):
    """One UR5e + LEAP hand task; see the module docstring.

    Args:
        task: The task name (``GraspChicken``), fixed by the registered id.
        **options: ``cameras``, ``image_size`` (default 128), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    suite = "ur5leap"
    gripper_type = "LeapHand"
    # The task-frame state (the gripper replicas') measured worse here at quick, DP: GraspChicken 13/25 ->
    # 4/25, StandCup 16/25 -> 6/25 (docs/VALIDITY.md): the hand experts' phases end when the fingers
    # stop moving, which only the proprio-state's finger velocities show. GraspChicken's memoryless expert
    # (no stillness gate) did not change that: 11/25 -> 2/25, p 0.012. Kept until one is not worse (with
    # the memoryless StandCup and OpenBox experts, expert version 2, not measured yet).
    state_version = "1"
    task_frame_state = False

    def _register_gripper(self) -> str:
        from h2r_envs.ur5leap.hand import leap_hand_class

        return leap_hand_class().__name__
