"""Seeded evaluation: run an actor on fixed evaluation seeds, envs batched in lockstep.

Evaluation seeds are ``100000 + i`` (``EVAL_SEED_BASE``), the same for every encoder, so two encoders
are compared episode by episode. Success is ``info["is_success"]`` true at any step; an episode ends
on success unless ``end_on_success=False``. An episode with a simulator warning is marked
``physics_error`` and counted as a failure. Each task's declared metrics (PushT's ``max_coverage``)
are kept per episode.

``n_envs`` envs run in lockstep; when an episode ends its env is reset with the next evaluation seed
as soon as the actor can start an episode in one slot (BC: at once; DP / ACT: at their next chunk),
instead of waiting for the slowest episode. Which seed meets which slot depends on the episodes
alone, so outcomes do not depend on where the envs run (``--workers``). When an env worker dies or
hangs, the workers are restarted and the evaluation is run once more from its first resets; its
episodes that had not finished carry ``retried`` (the reason), a second failure is an error.

The envs run with ``lazy_pixels``: frames are rendered only when the actor reads them
(``actor.needs_observation()``; always for BC, at chunk boundaries for DP / ACT) and encoded for all
active envs in one encoder call per camera. ``lazy=False`` renders and encodes every step instead
(the actions are the same; a test checks it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from encoders.base import Encoder
from h2r_base.errors import H2RError
from h2r_base.progress import progress_bar
from h2r_envs.specs import EpisodeMetric, get_spec
from h2r_eval.envpool import EnvWorkerError, env_group
from h2r_eval.policies.base import Actor

EVAL_SEED_BASE = 100_000


def eval_seeds(n: int) -> list[int]:
    """The first ``n`` evaluation seeds."""
    return [EVAL_SEED_BASE + i for i in range(n)]


@dataclass(frozen=True)
class EvalSettings:
    """How the envs of one evaluation are made and when an episode ends."""

    cameras: tuple[str, ...]
    """Cameras rendered for the encoder."""
    image_size: int
    """Side of the rendered frames."""
    lighting: str = "default"
    """Evaluation lighting (``default`` | ``disturbed`` | ``randomized``)."""
    max_episode_steps: int | None = None
    """Episode limit (``None``: the env's own)."""
    end_on_success: bool = True
    """End an episode at its first success."""
    n_envs: int = 8
    """Envs stepped in lockstep."""
    lazy: bool = True
    """Render and encode only the steps the actor reads."""
    workers: int = 1
    """Processes the envs are spread over (:mod:`h2r_eval.envpool`); outcomes do not depend on it."""
    env_options: dict[str, Any] = field(default_factory=dict)
    """Further env constructor options (an action mode, ...), as the demos were recorded with."""


@dataclass
class RolloutTimings:
    """Seconds spent per part of the evaluation loop."""

    sim: float = 0.0
    render: float = 0.0
    encode: float = 0.0
    policy: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return {f"{k}_s": round(getattr(self, k), 3) for k in ("sim", "render", "encode", "policy")}


@dataclass
class Evaluation:
    """What :func:`evaluate` returns."""

    episodes: list[dict[str, Any]]
    """Per episode ``{seed, success, length, physics_error, subgoals, return, first_success_step}`` plus
    the task's metrics, in seed order."""
    timings: RolloutTimings
    frames_encoded: int


@dataclass
class EpisodeRecord:
    """The running record of one episode, updated after every step."""

    seed: int
    metrics: tuple[EpisodeMetric, ...] = ()
    data: dict[str, Any] = field(init=False)

    def __post_init__(self):
        self.data = {"seed": self.seed, "success": False, "length": 0, "physics_error": False, "subgoals": {},
                     "return": 0.0, "first_success_step": None}

    def update(self, reward: float, terminated: bool, truncated: bool, info: dict[str, Any],
               end_on_success: bool) -> bool:
        """Add one step; returns whether the episode is over."""
        rec = self.data
        rec["length"] += 1
        rec["return"] += float(reward)
        for k, v in info["subgoals"].items():
            rec["subgoals"][k] = rec["subgoals"].get(k, False) or bool(v)
        if info["physics_warnings"] > 0:
            rec["physics_error"] = True
        for m in self.metrics:
            rec[m.name] = m.update(rec.get(m.name), float(info[m.info_key]))
        if info["is_success"] and rec["first_success_step"] is None:
            rec["first_success_step"] = rec["length"]
        done = terminated or truncated or (end_on_success and info["is_success"]) or rec["physics_error"]
        if done:
            rec["success"] = rec["first_success_step"] is not None and not rec["physics_error"]
        return done


def actor_inputs(encoder: Encoder, reads: str, cameras: tuple[str, ...], frames: dict[str, np.ndarray] | None,
                 states: np.ndarray | None = None) -> Any:
    """What an actor that ``reads`` this gets for a batch: the encoder's pooled features ``(B, C*D)`` (the
    cameras concatenated), its tokens ``{camera: (B, N, D)}`` or the frames themselves; a pseudo-encoder
    (no pixels) reads ``states`` ``(B, d)`` instead of ``frames``."""
    if not encoder.needs_pixels:
        return encoder.encode(None, state=states).numpy()
    assert frames is not None, f"{encoder.name} reads pixels"
    if reads == "pixels":
        return frames
    if reads == "tokens":
        return {c: encoder.tokens(frames[c]).numpy() for c in cameras}
    return np.concatenate([encoder.encode(frames[c]).numpy() for c in cameras], axis=1)


class Observer:
    """Turns the current state of the active envs into what the actor reads, timing and counting frames."""

    def __init__(self, encoder: Encoder, reads: str, cameras: tuple[str, ...], timings: RolloutTimings):
        self.encoder, self.reads, self.cameras, self.timings = encoder, reads, cameras, timings
        self.frames_encoded = 0

    def observe(self, envs, slots: list[int]) -> Any:
        """The actor's input for the envs of ``slots`` (an :mod:`h2r_eval.envpool` group)."""
        enc = self.encoder
        t0 = time.perf_counter()
        if not enc.needs_pixels:  # a pseudo-encoder over the privileged state
            x = actor_inputs(enc, self.reads, self.cameras, None, np.stack(envs.call("privileged_state", slots)))
            self.timings.encode += time.perf_counter() - t0
            return x
        views = envs.call("render_pixels", slots)
        frames = {c: np.stack([v[c] for v in views]) for c in self.cameras}
        t1 = time.perf_counter()
        self.timings.render += t1 - t0
        if self.reads != "pixels":
            self.frames_encoded += len(slots) * len(self.cameras)
        x = actor_inputs(enc, self.reads, self.cameras, frames)
        self.timings.encode += time.perf_counter() - t1
        return x


class NonFiniteActionError(H2RError):
    """A policy produced NaN or infinity (the message names the policy, the step and the seed)."""


def eval_env_kwargs(encoder: Encoder, settings: EvalSettings) -> dict[str, Any]:
    """The constructor options of the evaluation envs: state mode for pseudo-encoders, lazy pixels otherwise."""
    kwargs: dict[str, Any] = {**settings.env_options, "image_size": settings.image_size, "lighting": settings.lighting}
    if encoder.needs_pixels:
        kwargs.update(cameras=tuple(settings.cameras), lazy_pixels=True)
    else:
        kwargs["obs_mode"] = "state"
    if settings.max_episode_steps is not None:
        kwargs["max_episode_steps"] = settings.max_episode_steps
    return kwargs


def _run_wave(envs, wave: list[int], n_envs: int, actor: Actor, observer: Observer, settings: EvalSettings,
              metrics: tuple[EpisodeMetric, ...], timings: RolloutTimings, on_done, started: list[int]) -> None:
    """Run the episodes of ``wave`` (evaluation seeds, in order) to their ends on ``n_envs`` slots of
    the group ``envs``.

    The first ``n_envs`` seeds start together; when an episode ends, its slot takes the next seed as
    soon as the actor can start one episode while the others go on (:meth:`Actor.can_restart`: BC at
    once, DP / ACT at their next chunk), otherwise once every slot has finished. The order in which
    seeds meet slots depends on the episodes alone, not on where the envs run. Seeds are appended to
    ``started`` as their episodes start.
    """
    pending = list(reversed(wave))
    records: dict[int, EpisodeRecord] = {}
    active: list[int] = []
    idle: list[int] = []

    def start(slots: list[int]) -> None:
        seeds = [pending.pop() for _ in slots]
        t0 = time.perf_counter()
        envs.call("reset", slots, [(s,) for s in seeds])
        timings.sim += time.perf_counter() - t0
        for slot, seed in zip(slots, seeds):
            records[slot] = EpisodeRecord(seed, metrics)
        actor.seed_episodes(slots, seeds)
        started.extend(seeds)

    while pending or active:
        if not active:  # a new batch: every slot starts an episode
            slots = list(range(min(n_envs, len(pending))))
            actor.reset(len(slots))
            start(slots)
            active, idle = slots, []
        elif idle and pending and actor.can_restart():
            slots = idle[: len(pending)]
            idle = idle[len(slots):]
            start(slots)
            actor.restart(slots)
            active = sorted(active + slots)
        proprio = np.stack(envs.call("agent_pos", active))
        x = observer.observe(envs, active) if not settings.lazy or actor.needs_observation() else None
        t1 = time.perf_counter()
        actions = actor.act(active, x, proprio)
        t2 = time.perf_counter()
        timings.policy += t2 - t1
        for i, a in zip(active, actions):
            if not np.isfinite(a).all():
                name = getattr(actor, "name", type(actor).__name__)
                raise NonFiniteActionError(
                    f"policy '{name}' gave a non-finite action {np.asarray(a).tolist()} at step {records[i].data['length']} "
                    f"of the episode with seed {records[i].seed}")
        steps = envs.call("step", active, [(np.clip(a, -1.0, 1.0),) for a in actions])
        still = []
        for i, (reward, terminated, truncated, info) in zip(active, steps):
            if records[i].update(reward, terminated, truncated, info, settings.end_on_success):
                on_done(records[i].data)
                idle.append(i)
            else:
                still.append(i)
        timings.sim += time.perf_counter() - t2  # env steps (frames are rendered in observe)
        active = still


def evaluate(env_id: str, encoder: Encoder, actor: Actor, seeds: list[int], settings: EvalSettings, *,
             finished: dict[int, dict[str, Any]] | None = None, on_episode: Callable[[dict], None] | None = None,
             progress: bool = True, desc: str = "eval") -> Evaluation:
    """Evaluate ``actor`` on ``seeds`` with ``settings.n_envs`` lockstep envs, each refilled with the
    next seed when its episode ends (see :func:`_run_wave`).

    ``actor.reads`` says what it gets each step (see :data:`h2r_eval.policies.base.INPUT_KINDS`).

    Args:
        finished: Episodes of ``seeds`` already run (a resumed cell): kept, not run again.
        on_episode: Called with each episode's record as soon as it ends (the pipeline saves it).
    """
    done: dict[int, dict[str, Any]] = dict(finished or {})
    todo = [s for s in seeds if s not in done]
    n_envs = max(1, min(settings.n_envs, len(todo)))
    envs = env_group(env_id, eval_env_kwargs(encoder, settings), n_envs, settings.workers) if todo else None
    metrics = get_spec(env_id).metrics
    timings = RolloutTimings()
    observer = Observer(encoder, actor.reads, tuple(settings.cameras), timings)
    bar = progress_bar(total=len(todo), desc=desc, unit="ep", enabled=progress)

    def on_done(record: dict[str, Any]) -> None:
        done[record["seed"]] = record
        bar.update(1)
        if on_episode is not None:
            on_episode(record)

    try:
        wave = todo
        # Sampling policies draw each episode's noise from its own generator, seeded by its evaluation
        # seed (Actor.seed_episodes); anything else drawn from torch's global generator, which torch
        # seeds at random in every process, is seeded from the first evaluation seed to run (and
        # restored afterwards), so a cell's episodes are the same in every run.
        started: list[int] = []
        retried: dict[int, str] = {}  # seeds running when a worker failed -> why

        def on_wave_done(record: dict[str, Any]) -> None:
            if record["seed"] in done:  # finished before its worker failed: the rerun is the same
                return
            if record["seed"] in retried:
                record["retried"] = retried[record["seed"]]
            on_done(record)

        for attempt in (0, 1):
            try:
                if wave:
                    with torch.random.fork_rng(devices=[]):
                        torch.manual_seed(wave[0])
                        _run_wave(envs, wave, n_envs, actor, observer, settings, metrics, timings, on_wave_done,
                                  started)
                break
            except EnvWorkerError as err:
                # A dead or hung env worker: new workers, and the evaluation once more from its first
                # resets (the same episodes: resets, actor and sampling are seeded from them).
                if attempt == 1:
                    raise
                retried = {s: str(err) for s in started if s not in done}
                started.clear()
                assert envs is not None  # there were episodes to run
                envs.restart()
    finally:
        bar.close()
        if envs is not None:
            envs.close()
    return Evaluation([done[s] for s in seeds], timings, observer.frames_encoded)
