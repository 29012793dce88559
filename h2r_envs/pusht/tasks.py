"""Diffusion Policy's PushT task on gym-pusht (declaration only)."""

from __future__ import annotations

from h2r_envs.specs import EpisodeMetric, TaskSpec, register_task

PUSHT = register_task(TaskSpec(
    env_id="h2r/PushT-PushT-v0",
    suite="pusht",
    task="PushT",
    entry_point="h2r_envs.pusht.env:PushTEnv",
    expert="h2r_envs.pusht.expert:PushTExpert",
    simulator="gym-pusht `PushT-v0` (pymunk)",
    cameras=("top",),
    default_cameras=("top",),
    max_episode_steps=300,
    instruction="push the T-shaped block onto the T-shaped target",
    subgoals=("coverage_50", "coverage_90"),
    # The scene is defined in gym-pusht's code (no asset files): its source is the fingerprint.
    assets=("gym_pusht:envs/pusht.py", "gym_pusht:envs/pymunk_override.py"),
    # Diffusion Policy's PushT score is the mean over episodes of the maximum coverage reached.
    metrics=(EpisodeMetric("max_coverage", info_key="coverage", reduce="max", label="score"),),
    tags=("sim", "pymunk", "benchmarking"),
))
