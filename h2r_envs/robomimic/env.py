"""Robomimic's Lift, MoveCan (``PickPlaceCan``) and Square (``NutAssemblySquare``) on robosuite 1.5.1.

The settings are those robomimic's image datasets were made with
(:mod:`h2r_envs.robomimic.robosuite_setup`), with 400-step rollouts. This is our own thin adapter,
not robosuite's ``GymWrapper``.

* Actions: robosuite's 7-D ``[-1, 1]`` action (end-effector delta position and axis-angle, gripper).
* Observation: ``pixels[<camera>]`` upright frames and ``agent_pos`` -- robomimic's low-dim robot
  inputs: end-effector position (3), quaternion (4, xyzw), gripper joint positions (2).
  ``obs_mode="state"`` gives robomimic's low-dim ``object`` + ``robot0_proprio-state`` vector.
* Fast path: ``hard_reset=False`` (a reset re-samples placements in the same model, ~4 ms instead of
  rebuilding the sim and GL context); frames come from our own ``MujocoCameras`` on robosuite's
  model with multisampling and the shadow map off and shadow / reflection / skybox flags cleared,
  re-applied after every reset; collision geoms hidden as robosuite's camera observations hide
  them; only requested cameras are rendered; robosuite's own camera observables are off.
* ``reset(seed=s)`` alone fixes the episode: robosuite's placement samplers and initial-joint noise
  draw from NumPy's global generator, which is seeded from ``self.np_random`` for the reset and
  restored afterwards, so nothing outside is disturbed. What robosuite draws once per model load
  (Lift's cube size) is drawn under seed 0, so it is the same in every process.
* ``info``: ``is_success`` (robosuite's ``_check_success``), ``subgoals``: Lift ``grasped``,
  ``lifted``; MoveCan ``grasped``, ``can_picked``; Square ``grasped``, ``nut_lifted``, ``nut_on_peg``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from h2r_envs.robomimic.robosuite_setup import make_robosuite
from h2r_envs.robomimic.tasks import ObjectReadout
from h2r_envs.robosuite import RobosuiteEnv
from h2r_envs.robosuite.adapter import PANDA_POS_LO, check_grasp, check_success, panda_agent_pos, soft_reset
from h2r_envs.specs import task_spec


class RobomimicEnv(RobosuiteEnv):
    """One robomimic task; see the module docstring for the contract details.

    Args:
        task: The task name (``Lift``), fixed by the registered id; its spec names the robosuite env.
        **options: ``cameras``, ``image_size`` (default 84), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    def __init__(self, task: str, *, image_size: int = 84, **options):
        spec = task_spec("robomimic", task)
        super().__init__(spec, image_size=image_size, **options)
        self.task = task
        self._task = spec.params
        self._load(lambda: make_robosuite(task))  # robosuite draws model details (Lift's cube size) at load time
        self.mark_episode_start()
        state_dim = len(self._state_vector())
        self._build_spaces(7, spaces.Box(PANDA_POS_LO, -PANDA_POS_LO, dtype=np.float32),
                           spaces.Box(-np.inf, np.inf, (state_dim,), np.float32))

    # --- hooks ---------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        self._soft_reset(self.np_random)
        self._cameras.refresh()
        self.mark_episode_start()

    def load_model_xml(self, xml: str) -> None:
        """Rebuild the simulation from a model XML (a robomimic demo's ``model_file``).

        Asset paths inside the XML are rewritten to this robosuite install by robosuite's own
        ``edit_model_xml`` (files recorded elsewhere carry absolute mesh paths of that machine); the
        cameras and lights are rebuilt on the new model.
        """
        rs = self._rs
        rs.reset_from_xml_string(rs.edit_model_xml(xml))
        rs.sim.reset()
        self._bind_model()

    def _bind_model(self) -> None:
        """(Re)build what lives on robosuite's compiled model: our cameras, the lights, the gripper."""
        super()._bind_model()
        self._gripper = self._rs.robots[0].gripper

    def set_flat_state(self, state: np.ndarray, *, reset_controllers: bool = False) -> None:
        """Set robosuite's flattened MuJoCo state ``[time, qpos, qvel]`` and refresh the observations.

        With ``reset_controllers`` robosuite's reset runs first, so the controller and gripper
        state that lives outside MuJoCo's (the gripper's integrated command, the OSC's references)
        starts as at the beginning of an episode -- what replaying a recorded episode needs, and what
        robomimic's ``reset_to`` does.
        """
        if reset_controllers:
            self._soft_reset_with(0)
        self._rs.sim.set_state_from_flattened(np.asarray(state, np.float64))
        self.sync_after_state_set()
        if reset_controllers:  # nullspace posture, references and goals from the state just set
            for controller in self._rs.robots[0].composite_controller.part_controllers.values():
                controller.update(force=True)
                controller.update_initial_joints(np.array(controller.joint_pos))
                controller.reset_goal()

    def _soft_reset_with(self, seed: int) -> None:
        self._obs = soft_reset(self._rs, seed)

    def mark_episode_start(self) -> None:
        """Take the current object height as the episode's start (subgoals measure lifts from it)."""
        self._start_z = float(self.object_pos()[2])

    def flat_state(self) -> np.ndarray:
        """robosuite's flattened MuJoCo state ``[time, qpos, qvel]`` (what robomimic files store)."""
        return np.array(self._rs.sim.get_state().flatten())

    def sync_after_state_set(self) -> None:
        """Recompute observations after the MuJoCo state was set from outside (dataset import)."""
        self._observe()

    def _sim_step(self, action: np.ndarray):
        reward = self._step_robosuite(action)
        return reward, False, self._sim_evaluate()

    def object_pos(self) -> np.ndarray:
        """World position of the task object (cube, can, square nut)."""
        return np.array(self._rs.sim.data.body_xpos[self._task.object_body(self._rs)])

    def _sim_evaluate(self) -> dict[str, Any]:
        rs = self._rs
        z = float(self.object_pos()[2])
        readout = ObjectReadout(
            success=check_success(rs),
            grasped=check_grasp(rs, self._gripper, self._task.object_geoms(rs)),
            z=z, height=z - self._start_z)
        subgoals = {k: bool(v) for k, v in self._task.subgoals(readout, rs).items()}
        return {"is_success": readout.success, "subgoals": subgoals}

    def _agent_pos(self) -> np.ndarray:
        return panda_agent_pos(self._obs)

    def _state_vector(self) -> np.ndarray:
        o = self._obs
        return np.concatenate([o["object-state"], o["robot0_proprio-state"]]).astype(np.float32)
