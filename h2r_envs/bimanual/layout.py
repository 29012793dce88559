"""What a dual-arm replica task is made of (declarations only; no simulator is imported here).

Two arms side by side at the long edge of a table, robosuite's ``parallel`` configuration: ``right``
is robosuite's ``robot0`` (at -y), ``left`` its ``robot1`` (at +y), both facing +x. A task lists its
parts -- movable boxes and our MJCF objects with free joints, and fixtures with none -- each with the
region it starts in, and the rubric computed from a :class:`Readout`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from h2r_envs.specs import TaskSpec, register_task

#: The arms in robosuite's robot order (the action and ``agent_pos`` are concatenated in this order).
ARMS = ("right", "left")
CAMERAS = ("front", "left_wrist", "right_wrist")
#: Where each of our camera names lives in the robosuite model.
MUJOCO_CAMERA = {"front": "front", "right_wrist": "robot0_eye_in_hand", "left_wrist": "robot1_eye_in_hand"}

#: The paper's protocol for its dual-arm tasks: 300 demos, three cameras, DP / ACT 9,000 epochs (we
#: evaluate 50 rollouts); ``quick`` is sized for a CPU: 30 demos, the front camera.
PRESET_OVERRIDES: dict[str, dict[str, Any]] = {
    "paper": {"n_demos": 300, "n_eval_episodes": 50, "image_size": 128, "cameras": CAMERAS,
              "training": {"chunked": {"epochs": 9000}}},
    "quick": {"n_demos": 30, "n_eval_episodes": 25, "image_size": 96, "encoder_input_size": 112},
    "smoke": {"max_episode_steps": 30},
}
#: A part counts as lifted this far above where it started (m).
LIFTED = 0.03

Region = tuple[float, float, float, float]
"""``(x_lo, x_hi, y_lo, y_hi)`` relative to the table's top centre (m), +x away from the robots, +y left."""


@dataclass(frozen=True)
class Part:
    """One object of a task.

    Attributes:
        name: Its name in the model and in the state vector.
        region: Where its origin starts (uniform).
        size: Half sizes (m) of a box (robosuite ``BoxObject``); ``None`` for an MJCF object.
        asset: An MJCF file under ``h2r_envs/assets`` (``bimanual/blue_bowl.xml``).
        rgba: A box's colour (an MJCF object has its own material).
        fixed: A fixture: no joint, posed per reset in the model.
        yaw_range: Turned uniformly within +- this (rad).
        rest_z: Height of its origin above the table top when it rests (a box: its half height); for a
            part that starts in another, above that one's origin.
        start_in: The part it starts in (``pink_box``): ``region`` is then relative to that part's
            origin, in its frame.
        ball: A sphere of radius ``size[0]`` (robosuite ``BallObject``) instead of a box.
        rolling: Rolling friction of its geoms (MuJoCo ``condim`` 6; crumpled paper rolls a little and
            stops): ``None`` keeps robosuite's contacts.
        touch_site: A site of the MJCF object whose contact normal forces a MuJoCo touch sensor reads
            (the scale's ``pad``): ``info[f"{name}_grams"]``, the load on it in grams.
        symmetry: How many headings about its vertical axis look the same: its yaw enters the state as
            ``(sin, cos)`` of ``symmetry`` times the yaw, so that indistinguishable poses are one value
            (``0``: round, no yaw in the state). ``None``: a box with equal x and y sides 4, any other box
            2, an MJCF object 1; a ball has no yaw in the state.
    """

    name: str
    region: Region
    size: tuple[float, float, float] | None = None
    asset: str | None = None
    rgba: tuple[float, float, float] = (0.8, 0.8, 0.8)
    fixed: bool = False
    yaw_range: float = 0.0
    rest_z: float = 0.0
    start_in: str | None = None
    ball: bool = False
    rolling: float | None = None
    touch_site: str | None = None
    symmetry: int | None = None

    @property
    def yaw_order(self) -> int:
        """:attr:`symmetry` with its default filled in (a ball: 0, no yaw)."""
        if self.ball:
            return 0
        if self.symmetry is not None:
            return self.symmetry
        if self.size is None:
            return 1
        return 4 if self.size[0] == self.size[1] else 2


@dataclass(frozen=True)
class Readout:
    """What the rubric of a step is computed from (world frame, m)."""

    pos: dict[str, np.ndarray]
    """Every part's origin."""
    yaw: dict[str, float]
    """Every part's heading about the vertical (rad)."""
    lifted: dict[str, float]
    """How far each movable part is above where it started."""
    grasped: dict[str, dict[str, bool]]
    """``grasped[arm][part]``: robosuite's grasp check (both fingers' pads on the part)."""
    table_z: float
    touch: dict[str, float]
    """Each touch sensor's load (grams), by part name."""

    def held(self, part: str) -> bool:
        """Either arm holds ``part``."""
        return any(g[part] for g in self.grasped.values())


@dataclass(frozen=True)
class BimanualTask:
    """The robosuite side of one dual-arm task."""

    parts: tuple[Part, ...]
    subgoals: Callable[[Readout], dict[str, bool]]
    success: Callable[[Readout], bool]
    front_camera: tuple[tuple[float, float, float], tuple[float, float, float]] = ((0.40, 0.0, 0.72),
                                                                                  (-0.06, 0.0, 0.0))
    """The ``front`` camera's (position, look-at point) relative to the table's top centre: high across the
    table from the arms, looking down at the workspace between them."""

    def part(self, name: str) -> Part:
        return next(p for p in self.parts if p.name == name)


def inside(r: Readout, name: str, container: str, radius: float, depth: float) -> bool:
    """``name``'s origin within ``radius`` (xy) of ``container``'s, at most ``depth`` above its base and
    not held: resting in it."""
    d = r.pos[name] - r.pos[container]
    return float(np.linalg.norm(d[:2])) < radius and -0.005 < d[2] < depth and not r.held(name)


def inside_box(r: Readout, name: str, box: str, half: tuple[float, float], depth: float) -> bool:
    """``name``'s origin within the open box's inner footprint (``half``: inner half sizes in the box's
    frame) and below its rim ``depth``, not held."""
    d = r.pos[name] - r.pos[box]
    c, s = np.cos(-r.yaw[box]), np.sin(-r.yaw[box])
    x, y = c * d[0] - s * d[1], s * d[0] + c * d[1]
    return abs(x) < half[0] and abs(y) < half[1] and d[2] < depth and not r.held(name)


def declare(suite_id: str, env_class: str, simulator: str, assets: tuple[str, ...], tags: tuple[str, ...], task: str,
            instruction: str, sim: BimanualTask, subgoals: tuple[str, ...], steps: int) -> TaskSpec:
    """Register one dual-arm task ``h2r/<suite_id>-<task>-v0`` (its expert: ``<suite>.expert:<task>Expert``)."""
    suite = suite_id.lower()
    return register_task(TaskSpec(
        env_id=f"h2r/{suite_id}-{task}-v0",
        suite=suite,
        task=task,
        entry_point=f"h2r_envs.bimanual.env:{env_class}",
        expert=f"h2r_envs.{suite}.expert:{task}Expert",
        simulator=simulator,
        cameras=CAMERAS,
        default_cameras=("front",),
        max_episode_steps=steps,
        instruction=instruction,
        subgoals=subgoals,
        assets=assets,
        preset_overrides=PRESET_OVERRIDES,
        tags=("sim", "robosuite", "real-replica", *tags, "bimanual"),
        params=sim,
    ))
