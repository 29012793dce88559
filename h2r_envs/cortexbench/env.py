"""CortexBench's MetaWorld tasks behind the h2r contract.

``h2r/CortexBench-Assembly-v0`` (``assembly-v3``), ``-ButtonPress-v0`` (``button-press-topdown-v3``),
``-Hammer-v0`` (``hammer-v3``) and the extended ``-BinPicking-v0``, ``-DrawerOpen-v0``: a Sawyer arm with a mocap end effector, 4-D actions (xyz delta
and gripper effort, as MetaWorld), 500-step episodes.

Observation: ``pixels[<camera>]`` upright uint8 frames (the four ``corner*`` cameras and ``topview``
come out rotated by 180 degrees from MetaWorld and are turned here) and ``agent_pos`` -- hand xyz and
gripper opening, the 4-D proprioception CortexBench feeds its BC policy. ``obs_mode="state"`` gives
MetaWorld's 39-D state with the goal visible.

Differences from ``gym.make("Meta-World/MT1", ...)``: the goal is observable and the observation
space bounds it by the task's goal space (MT1 bounds the goal dims to ``[0, 0]`` while filling them,
so ``check_env`` fails); object placement is drawn from ``self.np_random`` so ``reset(seed=s)`` alone
fixes the episode; observations are float32.

``info`` scalars beside the contract keys: ``near_object``, ``grasp_reward``, ``in_place_reward``.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from h2r_envs.core import H2REnv
from h2r_envs.cortexbench.metaworld_adapter import draw_placements_at_reset, observation_now, observe_the_goal
from h2r_envs.lighting import SceneLighting
from h2r_envs.rendering import MujocoCameras
from h2r_envs.specs import task_spec
from h2r_envs.taskframe import quaternion_outer

_FLIPPED = ("corner", "corner2", "corner3", "corner4", "topview")


class CortexBenchEnv(H2REnv):
    """One CortexBench MetaWorld task; see the module docstring for the contract details.

    Args:
        task: The task name (``Assembly``), fixed by the registered id; its spec names the MetaWorld env.
        **options: ``cameras``, ``image_size`` (default 224), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    def __init__(self, task: str, *, image_size: int = 224, **options):
        spec = task_spec("cortexbench", task)
        super().__init__(spec, image_size=image_size, **options)
        from metaworld.env_dict import ALL_V3_ENVIRONMENTS

        world = spec.params
        self.metaworld_name = world.env_name
        mw = ALL_V3_ENVIRONMENTS[world.env_name](width=self.image_size, height=self.image_size)
        # What MT1's task objects would set, minus the frozen random vector: placements are drawn
        # from np_random at every reset, and the goal is part of the observation.
        draw_placements_at_reset(mw)
        observe_the_goal(mw)
        self._mw = mw
        self._subgoal_keys = world.subgoals

        mw_space = mw.sawyer_observation_space
        low, high = mw_space.low.astype(np.float32), mw_space.high.astype(np.float32)
        self._state_low, self._state_high = low, high
        state_space = spaces.Box(low, high, dtype=np.float32)
        agent_pos_space = spaces.Box(low[:4], high[:4], dtype=np.float32)
        self._build_spaces(4, agent_pos_space, state_space)

        self._scene_lighting = SceneLighting(mw.model, mw.data)
        self._cameras = MujocoCameras(mw.model, self.image_size, flip=_FLIPPED)  # its GL context: at the first frame
        self._state = np.zeros(low.shape, np.float32)
        self._warning_counts = mw.data.warning.number  # a live view of MuJoCo's warning counters
        self._warnings_at_reset = 0

    # --- hooks --------------------------------------------------------------------------------
    def _sim_reset(self) -> None:
        self._mw.np_random = self.np_random
        mw = self._mw
        mw.reset()
        # MetaWorld's reset returns positions from before the objects were placed (no mj_forward
        # after reset_model); recompute so the first observation and frame show the real scene.
        mujoco.mj_forward(mw.model, mw.data)
        obs = observation_now(mw)
        self._state = np.clip(obs.astype(np.float32), self._state_low, self._state_high)
        self._warnings_at_reset = sum(self._warning_counts.tolist())

    def _sim_step(self, action: np.ndarray):
        obs, reward, _, truncated, info = self._mw.step(action)
        self._state = obs.astype(np.float32)
        return reward, truncated, self._contract_info(info)

    def _contract_info(self, mw_info: dict[str, Any]) -> dict[str, Any]:
        """MetaWorld's info in the contract layout (its ``success`` becomes ``is_success``).

        MetaWorld's scalars are Python or numpy floats (a float subclass) and are passed on as they are.
        """
        return {
            "is_success": mw_info["success"] > 0,
            "subgoals": {name: bool(mw_info[key] >= thr) for name, key, thr in self._subgoal_keys},
            "near_object": mw_info["near_object"],
            "grasp_reward": mw_info["grasp_reward"],
            "in_place_reward": mw_info["in_place_reward"],
        }

    def _sim_evaluate(self):
        _, info = self._mw.evaluate_state(self._state.astype(np.float64), np.zeros(4, np.float32))
        return self._contract_info(info)

    def _render_camera(self, camera: str) -> np.ndarray:
        return self._cameras.render(self._mw.data, camera)

    def _agent_pos(self) -> np.ndarray:
        return self._state[:4].copy()

    def _physics_warnings(self) -> int:
        count = sum(self._warning_counts.tolist()) - self._warnings_at_reset
        return count + int(self._mw._did_see_sim_exception)

    def privileged_state(self) -> np.ndarray:
        return self._state.copy()

    @classmethod
    def task_frame(cls, states: np.ndarray) -> np.ndarray:
        """MetaWorld's vector without its previous-frame copy (``[18:36]``, a velocity in disguise),
        each object quaternion as ``q q^T`` (MetaWorld mixes component orders and signs between tasks):
        hand (3), gripper opening (1), per object position (3) and rotation (10), goal (3)."""
        s = np.asarray(states, np.float32)
        return np.concatenate([s[..., 0:7], quaternion_outer(s[..., 7:11]), s[..., 11:14],
                               quaternion_outer(s[..., 14:18]), s[..., 36:39]], axis=-1)

    @property
    def metaworld_env(self):
        """The underlying MetaWorld env (read-only use: experts read its state)."""
        return self._mw

    def close(self) -> None:
        self._cameras.close()
        self._mw.close()
