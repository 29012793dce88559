"""Seeded evaluation: run a policy on fixed evaluation seeds, envs batched in lockstep.

Evaluation seeds are ``100000 + i`` (``EVAL_SEED_BASE``), the same for every encoder, so two encoders
are compared episode by episode. Success is ``info["is_success"]`` true at any step; an episode ends
on success unless ``end_on_success=False``. An episode with a MuJoCo warning is marked
``physics_error`` and counted as a failure.

Frames are rendered only when the policy reads them (``actor.needs_observation()``; always for BC,
at chunk boundaries for DP / ACT) and encoded for all active envs in one encoder call per camera.
``lazy=False`` renders and encodes every step instead (the actions are the same; a test checks it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

from encoders.base import Encoder

EVAL_SEED_BASE = 100_000


def eval_seeds(n: int) -> list[int]:
    """The first ``n`` evaluation seeds."""
    return [EVAL_SEED_BASE + i for i in range(n)]


@dataclass
class RolloutTimings:
    """Seconds spent per part of the evaluation loop."""

    sim: float = 0.0
    render: float = 0.0
    encode: float = 0.0
    policy: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return {f"{k}_s": round(getattr(self, k), 3) for k in ("sim", "render", "encode", "policy")}


def evaluate(
    env_id: str,
    encoder: Encoder,
    actor: Any,
    seeds: list[int],
    *,
    cameras: tuple[str, ...],
    image_size: int,
    lighting: str = "default",
    max_episode_steps: int | None = None,
    end_on_success: bool = True,
    n_envs: int = 8,
    progress: bool = True,
    desc: str = "eval",
    lazy: bool = True,
) -> tuple[list[dict[str, Any]], RolloutTimings, int]:
    """Evaluate ``actor`` on ``seeds``.

    The actor has ``reset(n)`` and ``act(slots, obs, agent_pos)``, and optionally ``inputs``
    (``features`` -- pooled embeddings ``(B, C*D)``, the default; ``tokens`` -- ``{camera: (B, N, D)}``;
    ``pixels`` -- ``{camera: uint8 (B, S, S, 3)}``) and ``needs_observation()`` (``obs`` is ``None``
    on steps it returns false).

    Returns:
        Per-episode records ``{seed, success, length, physics_error, subgoals, return,
        first_success_step}`` (plus ``max_coverage`` where the env reports ``coverage``) in seed order, the time breakdown and the number of frames encoded.
    """
    obs_mode = "pixels" if encoder.needs_pixels else "state"
    kwargs: dict[str, Any] = {"image_size": image_size, "lighting": lighting, "obs_mode": obs_mode}
    if encoder.needs_pixels:
        kwargs["cameras"] = tuple(cameras)
    if max_episode_steps is not None:
        kwargs["max_episode_steps"] = max_episode_steps
    n_envs = max(1, min(n_envs, len(seeds)))
    envs = [gym.make(env_id, **kwargs) for _ in range(n_envs)]
    for env in envs:
        env.unwrapped.defer_pixels = True
    inputs = getattr(actor, "inputs", "features")
    needs_observation = getattr(actor, "needs_observation", None) if lazy else None
    timings = RolloutTimings()
    records: dict[int, dict[str, Any]] = {}
    frames_encoded = 0
    bar = tqdm(total=len(seeds), desc=desc, unit="ep", disable=not progress, leave=False)
    try:
        for start in range(0, len(seeds), n_envs):
            wave = seeds[start : start + n_envs]
            actor.reset(len(wave))
            t0 = time.perf_counter()
            for i, s in enumerate(wave):
                envs[i].reset(seed=s)
            timings.sim += time.perf_counter() - t0
            state = [
                {"seed": s, "success": False, "length": 0, "physics_error": False, "subgoals": {},
                 "return": 0.0, "first_success_step": None}
                for s in wave
            ]
            active = list(range(len(wave)))
            step = 0
            while active:
                step += 1
                if step % 25 == 0:
                    bar.set_postfix(step=step, active=len(active), refresh=True)
                bases = [envs[i].unwrapped for i in active]
                proprio = np.stack([b.agent_pos() for b in bases])
                x = None
                t0 = time.perf_counter()
                if needs_observation is None or needs_observation():
                    if encoder.needs_pixels:
                        views = [b.render_pixels() for b in bases]
                        frames = {c: np.stack([v[c] for v in views]) for c in cameras}
                        t1 = time.perf_counter()
                        timings.render += t1 - t0
                        t0 = t1
                        if inputs == "pixels":
                            x = frames
                        elif inputs == "tokens":
                            x = {c: encoder.tokens(frames[c]).numpy() for c in cameras}
                        else:
                            x = np.concatenate([encoder.encode(frames[c]).numpy() for c in cameras], axis=1)
                        if inputs != "pixels":
                            frames_encoded += len(active) * len(cameras)
                    else:
                        x = encoder.encode(None, state=np.stack([b.privileged_state() for b in bases])).numpy()
                t1 = time.perf_counter()
                actions = actor.act(active, x, proprio)
                t2 = time.perf_counter()
                timings.encode += t1 - t0
                timings.policy += t2 - t1
                still = []
                for i, a in zip(active, actions):
                    _, r, term, trunc, info = envs[i].step(np.clip(a, -1.0, 1.0))
                    rec = state[i]
                    rec["length"] += 1
                    rec["return"] += float(r)
                    for k, v in info["subgoals"].items():
                        rec["subgoals"][k] = rec["subgoals"].get(k, False) or bool(v)
                    if info["physics_warnings"] > 0:
                        rec["physics_error"] = True
                    if "coverage" in info:  # PushT: DP's score is the mean of the per-episode maximum
                        rec["max_coverage"] = max(rec.get("max_coverage", 0.0), float(info["coverage"]))
                    if info["is_success"] and rec["first_success_step"] is None:
                        rec["first_success_step"] = rec["length"]
                    done = term or trunc or (end_on_success and info["is_success"]) or rec["physics_error"]
                    if done:
                        rec["success"] = rec["first_success_step"] is not None and not rec["physics_error"]
                        records[rec["seed"]] = rec
                        bar.update(1)
                    else:
                        still.append(i)
                timings.sim += time.perf_counter() - t2  # env steps (frames are rendered above)
                active = still
    finally:
        bar.close()
        for env in envs:
            env.close()
    return [records[s] for s in seeds], timings, frames_encoded
