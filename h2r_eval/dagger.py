"""DAgger on the harness's demos: ``--demos expert+dagger:ROUNDS`` (Ross, Gordon & Bagnell, AISTATS 2011).

A cell trained so goes through ``ROUNDS`` rounds before its final training. Round ``r`` trains the
policy on the expert's demos plus the episodes of rounds ``1 .. r-1``, rolls it out from every training
demo seed with the task's expert labelling each state the policy visits (the policy's actions run:
DAgger's mixing weight β is 0 after the expert's own demos, the common choice), and keeps those
episodes. The cell's policy is then trained on everything and evaluated as usual, so a cell costs
``ROUNDS`` extra trainings and ``ROUNDS × demos`` extra episodes.

Only tasks whose experts label any state can take it (:attr:`h2r_envs.experts.Expert.labels_any_state`:
an expert whose action is a function of the current state alone; one that keeps phases between steps
would label the policy's states with the phase of its own path).

Each round's episodes are a demo-store entry of their own, keyed by the cell's demo entry, the run, the
training seed and the round (``meta.json``'s ``dagger``), so a killed cell resumes at its first missing
episode (training is deterministic, so the retrained policy is the one that was killed), and their
features are cached like the demos'. The rollouts run in this process with the preset's episode limit
and the demos' lighting and env options; an encoder that reads no pixels rolls out in state mode and
its episodes hold no frames. The round count is part of the run's configuration (``dagger_rounds``)
and of the report's protocol column, so such cells never share a result file or a table row with
plain-demo cells. With the preset's ``demo_plan_steps`` the rounds' episodes carry the expert's plan
from every state the policy visits, as the demos do: a chunked policy's labels along the policy's
path would otherwise answer deviations it has not made yet.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from h2r_base.errors import ConfigError
from h2r_base.plugins import resolve
from h2r_base.progress import progress_bar
from h2r_envs.specs import TaskSpec, all_specs

if TYPE_CHECKING:
    from h2r_eval.data import DemoSet
    from h2r_eval.pipeline import Run, TaskPlan
    from h2r_eval.policies.base import Actor

#: ``RunRequest.demos`` for expert demos followed by DAgger rounds: this prefix, then the round count.
DAGGER_PREFIX = "expert+dagger:"
MAX_ROUNDS = 20


def dagger_rounds(demos: str) -> int | None:
    """The round count of ``expert+dagger:ROUNDS`` (``None`` for any other demo source).

    Raises:
        ConfigError: ``ROUNDS`` is not an integer in ``1 .. MAX_ROUNDS``.
    """
    if not demos.startswith(DAGGER_PREFIX):
        return None
    text = demos[len(DAGGER_PREFIX):]
    if not text.isdigit() or not 1 <= int(text) <= MAX_ROUNDS:
        raise ConfigError(f"--demos {DAGGER_PREFIX}ROUNDS needs ROUNDS in 1..{MAX_ROUNDS}, got '{text}'")
    return int(text)


def labels_any_state(spec: TaskSpec) -> bool:
    return bool(resolve(spec.expert).labels_any_state)


def check_labellers(specs: list[TaskSpec]) -> None:
    """Refuse tasks whose experts cannot label another policy's states (names the suites that can)."""
    for spec in specs:
        if not labels_any_state(spec):
            able = sorted({s.suite for s in all_specs() if labels_any_state(s)})
            raise ConfigError(f"--demos {DAGGER_PREFIX}: the expert of {spec.env_id} keeps phases between steps, so it "
                              f"cannot label the states of a policy; DAgger runs on the suites whose experts can: "
                              f"{', '.join(able)}")


def round_meta(demos: DemoSet, run_id: str, seed: int, rnd: int, pixels: bool) -> dict[str, Any]:
    """The demo-store key of one round's episodes."""
    return {**demos.meta, "dagger": {"demos": demos.directory.name, "run": run_id, "train_seed": seed,
                                     "round": rnd, "pixels": pixels}}


def train(job: Run, plan: TaskPlan, demos: DemoSet, good: list[int], episodes: list[dict], seed: int,
          rounds: int) -> tuple[Actor, list[dict]]:
    """Train one cell's policy with ``rounds`` DAgger rounds (what :meth:`Run.train` returns)."""
    data = list(episodes)
    store, env_id = job.request.demo_store, plan.spec.env_id
    prints = job.record.data["fingerprints"].setdefault("dagger", {}).setdefault(env_id, {})
    prints[str(seed)] = []
    for rnd in range(1, rounds + 1):
        entry = store.open(round_meta(demos, job.record.id, seed, rnd, job.encoder.needs_pixels), good)
        missing = entry.missing(good)
        if missing:
            actor, _ = job.train(plan, data, seed, desc=f"train {job.policy.name} {plan.spec.task} seed {seed} "
                                                        f"(dagger round {rnd} of {rounds})", checkpoints=False)
            label_episodes(job, plan, actor, entry, missing, seed, desc=f"dagger round {rnd} {plan.spec.task} "
                                                                        f"seed {seed}")
        prints[str(seed)].append(entry.fingerprint)
        data += job.training_episodes(plan, entry, good)
    return job.train(plan, data, seed)


def label_episodes(job: Run, plan: TaskPlan, actor: Actor, entry: DemoSet, seeds: list[int], train_seed: int,
                   desc: str) -> None:
    """Roll ``actor`` out from each of ``seeds``, the expert labelling every step, into ``entry``."""
    import gymnasium as gym

    from h2r_envs import experts
    from h2r_eval.data import record_episode
    from h2r_eval.rollout import EvalSettings, actor_inputs, eval_env_kwargs

    r, encoder, t0 = job.request, job.encoder, time.perf_counter()
    # the evaluation's envs (state mode for an encoder without pixels, its step limit) at the demos'
    # lighting, with every frame in the observation: the episode keeps them
    settings = EvalSettings(cameras=plan.cameras, image_size=plan.preset.image_size, lighting=r.demo_lighting,
                            max_episode_steps=plan.preset.max_episode_steps, env_options=dict(r.env_options))
    kwargs = eval_env_kwargs(encoder, settings)
    kwargs.pop("lazy_pixels", None)
    env, expert, steps = gym.make(plan.spec.env_id, **kwargs), experts.make(plan.spec.env_id), 0
    base = env.unwrapped

    def policy(obs: Any, state: np.ndarray) -> np.ndarray:
        x = None
        if actor.needs_observation():
            frames = {c: obs["pixels"][c][None] for c in plan.cameras} if encoder.needs_pixels else None
            x = actor_inputs(encoder, actor.reads, plan.cameras, frames, state[None])
        return actor.act([0], x, base.agent_pos()[None])[0]

    bar = progress_bar(total=len(seeds), desc=desc, unit="ep", enabled=r.progress)
    try:
        for s in seeds:
            actor.reset(1)
            actor.seed_episodes([0], [s])
            with torch.random.fork_rng(devices=[]), torch.no_grad():
                torch.manual_seed(s)
                episode = record_episode(env, expert, s, policy=policy, plan_steps=plan.preset.demo_plan_steps)
            entry.write(s, episode, train_seed=train_seed)
            steps += len(episode)
            bar.update(1)
    finally:
        bar.close()
        env.close()
    job.record.count(dagger_steps=steps)
    job.record.time(dagger_s=time.perf_counter() - t0)
