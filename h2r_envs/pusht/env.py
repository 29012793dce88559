"""``h2r/PushT-PushT-v0``: Diffusion Policy's PushT task on gym-pusht 0.1.8 (pymunk).

A circular agent pushes a T-shaped block onto a fixed T-shaped target in a 512x512 workspace.

* Observation: ``pixels["top"]`` -- gym-pusht's top-down frame at ``image_size`` (default 96, as DP
  and lerobot use) -- and ``agent_pos``, the agent position in workspace pixels ``[0, 512]``.
  ``obs_mode="state"``: ``[agent_x, agent_y, block_x, block_y, block_angle]`` (angle in ``[-pi, pi)``).
* Action: ``Box(-1, 1, (2,))`` mapped linearly to the agent's target position in ``[0, 512]^2``
  (gym-pusht's PD controller tracks it).
* Success: ``is_success`` is gym-pusht's own (coverage of the target > 95%); ``info["coverage"]``
  every step; subgoals ``coverage_50`` / ``coverage_90``. Episodes last 300 steps. Diffusion
  Policy's PushT score is the mean over episodes of the maximum coverage reached; the harness
  records ``max_coverage`` per episode.
* Lighting: there is no light in a 2-D scene, so the modes act on the frame's colours with the
  constants of :mod:`h2r_envs.lighting`: ``disturbed`` scales by ``DISTURBED_INTENSITY`` and tints by
  ``DISTURBED_TINT``; ``randomized`` draws intensity and tint per reset (after the placement draw).
* ``physics_warnings`` is always 0 (pymunk reports none).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from h2r_envs.core import H2REnv
from h2r_envs.lighting import colour_shift
from h2r_envs.specs import task_spec

WORKSPACE = 512.0


class PushTEnv(H2REnv):
    """PushT; see the module docstring for the contract details.

    Args:
        task: ``PushT``, fixed by the registered id.
        **options: ``cameras``, ``image_size`` (default 96), ``lighting``, ``obs_mode``, ``lazy_pixels``,
            ``render_mode``: see :class:`h2r_envs.core.H2REnv`.
    """

    def __init__(self, task: str = "PushT", *, image_size: int = 96, **options):
        super().__init__(task_spec("pusht", task), image_size=image_size, **options)
        import os
        import warnings

        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pygame's pkg_resources deprecation notice
            from gym_pusht.envs.pusht import PushTEnv as GymPushT

        self._sim = GymPushT(obs_type="state", render_mode="rgb_array", observation_width=self.image_size,
                             observation_height=self.image_size)
        # The agent overshoots its target a little under PD control; block and agent stay well inside.
        lo, hi = -64.0, WORKSPACE + 64.0
        agent_space = spaces.Box(lo, hi, (2,), np.float32)
        state_space = spaces.Box(np.array([lo, lo, lo, lo, -math.pi], np.float32),
                                 np.array([hi, hi, hi, hi, math.pi], np.float32), dtype=np.float32)
        self._lo, self._hi = state_space.low, state_space.high
        self._build_spaces(2, agent_space, state_space)
        self._colour: np.ndarray = np.ones(3, np.float32)

    @property
    def pymunk_env(self):
        """The gym-pusht env inside (experts read its state)."""
        return self._sim

    def _sim_reset(self) -> None:
        self._sim.np_random = self.np_random
        self._sim.reset()
        self._colour = np.ones(3, np.float32)

    def _apply_lighting(self, mode: str, rng: np.random.Generator) -> None:
        intensity, tint, _ = colour_shift(mode, rng)  # a 2-D scene: no light direction to turn
        self._colour = (intensity * tint).astype(np.float32)

    def _contract_info(self, coverage: float, success: bool) -> dict:
        return {"is_success": bool(success), "subgoals": {"coverage_50": coverage > 0.5, "coverage_90": coverage > 0.9},
                "coverage": float(coverage)}

    def _sim_step(self, action: np.ndarray):
        target = (np.clip(action, -1.0, 1.0).astype(np.float64) + 1.0) * (WORKSPACE / 2)
        _, reward, _, _, info = self._sim.step(target)
        return float(reward), False, self._contract_info(info["coverage"], info["is_success"])

    def _sim_evaluate(self):
        coverage = self._sim._get_coverage()
        return self._contract_info(coverage, coverage > self._sim.success_threshold)

    def _render_camera(self, camera: str) -> np.ndarray:
        img = self._sim._render()
        if self.lighting != "default":
            img = np.clip(img.astype(np.float32) * self._colour, 0, 255).astype(np.uint8)
        return np.ascontiguousarray(img)

    def _agent_pos(self) -> np.ndarray:
        p = self._sim.agent.position
        return np.clip(np.array([p.x, p.y], np.float32), self._lo[:2], self._hi[:2])

    def _physics_warnings(self) -> int:
        return 0

    def privileged_state(self) -> np.ndarray:
        s = self._sim
        angle = (s.block.angle + math.pi) % (2 * math.pi) - math.pi
        state = np.array([s.agent.position.x, s.agent.position.y, s.block.position.x, s.block.position.y, angle],
                         np.float32)
        return np.clip(state, self._lo, self._hi)

    def close(self) -> None:
        self._sim.close()
