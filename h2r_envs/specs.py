"""The task catalogue: one :class:`TaskSpec` per registered id.

This module imports no simulator, so ``import h2r_envs`` stays light; suites are derived from the
specs rather than kept as separate hand lists.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from h2r_envs.errors import UnknownNameError


@dataclass(frozen=True)
class TaskSpec:
    """What the registry and the harness need to know about one task without building it.

    Attributes:
        env_id: Gymnasium id, ``h2r/<Suite>-<Task>-v<N>``.
        suite: Lowercase suite name used on the command line (``cortexbench``).
        task: The paper's task name (``Assembly``).
        entry_point: ``module:Class`` string; imported only by ``gym.make``.
        kwargs: Constructor keyword arguments fixed by the id.
        cameras: Every camera the env can render.
        default_cameras: Cameras used when the caller names none.
        max_episode_steps: Episode limit applied by the registry.
        instruction: The short language instruction placed in ``info["task"]``.
        tags: Free-form tags (``sim``, ``benchmarking``).
    """

    env_id: str
    suite: str
    task: str
    entry_point: str
    kwargs: dict[str, Any]
    cameras: tuple[str, ...]
    default_cameras: tuple[str, ...]
    max_episode_steps: int
    instruction: str
    tags: tuple[str, ...] = field(default_factory=tuple)


_METAWORLD_CAMERAS = ("corner", "corner2", "corner3", "corner4", "topview", "gripperPOV", "behindGripper")


def _cortexbench(task: str, metaworld_name: str, instruction: str) -> TaskSpec:
    return TaskSpec(
        env_id=f"h2r/CortexBench-{task}-v0",
        suite="cortexbench",
        task=task,
        entry_point="h2r_envs.cortexbench.env:CortexBenchEnv",
        kwargs={"metaworld_name": metaworld_name},
        cameras=_METAWORLD_CAMERAS,
        default_cameras=("corner2",),
        max_episode_steps=500,
        instruction=instruction,
        tags=("sim", "metaworld", "benchmarking"),
    )


_ROBOSUITE_CAMERAS = ("agentview", "robot0_eye_in_hand", "frontview", "birdview", "sideview", "robot0_robotview")


def _robomimic(task: str, instruction: str) -> TaskSpec:
    return TaskSpec(
        env_id=f"h2r/Robomimic-{task}-v0",
        suite="robomimic",
        task=task,
        entry_point="h2r_envs.robomimic.env:RobomimicEnv",
        kwargs={"task": task},
        cameras=_ROBOSUITE_CAMERAS,
        default_cameras=("agentview", "robot0_eye_in_hand"),
        max_episode_steps=400,  # robomimic's rollout horizon
        instruction=instruction,
        tags=("sim", "robosuite", "benchmarking"),
    )


SPECS: tuple[TaskSpec, ...] = (
    # The paper's headline table starts with Robomimic (robosuite 1.5.1, robomimic's dataset settings).
    _robomimic("Lift", "lift the cube"),
    _robomimic("MoveCan", "move the can into its bin"),
    _robomimic("Square", "put the square nut onto the square peg"),
    # CortexBench's MetaWorld task choice.
    _cortexbench("Assembly", "assembly-v3", "put the ring onto the peg"),
    _cortexbench("ButtonPress", "button-press-topdown-v3", "press the button down from the top"),
    _cortexbench("Hammer", "hammer-v3", "hammer the nail into the wall"),
    TaskSpec(
        env_id="h2r/PushT-PushT-v0",
        suite="pusht",
        task="PushT",
        entry_point="h2r_envs.pusht.env:PushTEnv",
        kwargs={},
        cameras=("top",),
        default_cameras=("top",),
        max_episode_steps=300,
        instruction="push the T-shaped block onto the T-shaped target",
        tags=("sim", "pymunk", "benchmarking"),
    ),
)

_BY_ID = {s.env_id: s for s in SPECS}


def env_ids() -> list[str]:
    """Every registered ``h2r/`` id, in catalogue order."""
    return [s.env_id for s in SPECS]


def suites() -> list[str]:
    """Every suite name, in catalogue order."""
    return list(dict.fromkeys(s.suite for s in SPECS))


def get_spec(env_id: str) -> TaskSpec:
    """The spec of ``env_id``; raises :class:`UnknownNameError` with the closest match."""
    try:
        return _BY_ID[env_id]
    except KeyError:
        raise UnknownNameError("env", env_id, _BY_ID) from None


def suite_specs(suite: str, tasks: list[str] | None = None) -> list[TaskSpec]:
    """Specs of one suite, optionally restricted to task names (``Assembly``) or full ids.

    Raises:
        UnknownNameError: for an unknown suite or task.
    """
    members = [s for s in SPECS if s.suite == suite]
    if not members:
        raise UnknownNameError("suite", suite, suites())
    if not tasks:
        return members
    by_name = {s.task: s for s in members} | {s.env_id: s for s in members}
    out = []
    for t in tasks:
        if t not in by_name:
            raise UnknownNameError(f"{suite} task", t, [s.task for s in members])
        out.append(by_name[t])
    return out
