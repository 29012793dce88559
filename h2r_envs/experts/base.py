"""The expert interface and the one loop that runs an expert through an env."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from h2r_envs.specs import TaskSpec


class Expert(ABC):
    """A scripted policy ``(obs, info) -> action`` that may read the bound env's privileged state.

    Args:
        spec: The task it solves (its ``params`` carry what the expert needs to know about it).
    """

    #: Bumped whenever the expert's behaviour changes, so cached demos are not reused across versions.
    version: str = "1"
    #: Whether its action is a function of the env's current state alone: bound with :meth:`reset` at any
    #: step of an episode it acts as if it had run from the start, so it can label states off its own
    #: path (what DAgger needs). An expert that keeps phases or counters between steps cannot.
    labels_any_state: bool = False

    def __init__(self, spec: TaskSpec):
        self.spec = spec

    def reset(self, env: gym.Env) -> None:
        """Bind to ``env`` for the episode that its last ``reset`` started."""
        self.env = env.unwrapped

    @abstractmethod
    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        """The next action, float32 in ``[-1, 1]``."""

    def __call__(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        return self.act(obs, info)


@dataclass
class ExpertStep:
    """One step of an expert episode."""

    obs: Any
    """The observation the action was chosen from."""
    state: np.ndarray
    """The privileged state at that observation, float32 ``(d,)``."""
    action: np.ndarray
    """The expert's action, float32 ``(a,)`` (the label, also when noise was added to what ran)."""
    reward: float
    """The reward of the step."""
    info: dict[str, Any]
    """The ``info`` after the action."""
    agent_pos: np.ndarray
    """The proprioception at that observation (``obs["agent_pos"]``; also in state mode)."""
    plan: np.ndarray | None = None
    """With ``plan_steps``: the expert's own next actions from that state, float32 ``(plan_steps, a)``
    (row 0 is ``action``), NaN rows past the plan's end (success or a simulator warning)."""


#: The second word of the seed of :func:`run_expert`'s action noise (the first is the episode's seed).
NOISE_STREAM = 0x4E015E


def expert_plan(env: gym.Env, expert: Expert, action: np.ndarray, info: dict[str, Any], steps: int) -> np.ndarray:
    """What ``expert`` would do from the env's current state (whose ``info`` is given) for ``steps``
    steps, without noise: its ``action`` now, then its action at each state that follows, float32
    ``(steps, a)``; NaN rows after a success or a new simulator warning end the plan. The env is put
    back where it was (its :meth:`~h2r_envs.core.H2REnv.snapshot`), nothing is rendered and the time
    limit does not apply. The expert must label any state (it is asked about states it never saw; it
    reads the env, not the observation)."""
    base = env.unwrapped
    plan: np.ndarray = np.full((steps, len(action)), np.nan, np.float32)
    plan[0] = action
    saved, warnings = base.snapshot(), info["physics_warnings"]  # counted since the reset
    try:
        for k in range(1, steps):
            info = base.simulate(plan[k - 1])
            if info["is_success"] or info["physics_warnings"] > warnings:
                break
            plan[k] = np.asarray(expert(None, info), np.float32)
    finally:
        base.restore(saved)
    return plan


def run_expert(env: gym.Env, expert: Expert, seed: int, *, action_noise: float = 0.0,
               policy: Callable[[Any, np.ndarray], np.ndarray] | None = None,
               plan_steps: int = 0) -> Iterator[ExpertStep]:
    """Run ``expert`` on ``env`` from ``reset(seed=seed)`` until success, termination or truncation.

    The expert acts only through ``env.step``. Yields one :class:`ExpertStep` per step.

    Args:
        action_noise: Standard deviation of Gaussian noise added to every dimension of the action
            the env executes (then clipped to ``[-1, 1]``), drawn from a generator seeded by ``seed``;
            each step still records the expert's own action. Demos recorded so visit states off the
            expert's path, labelled with how the expert corrects them (DART, Laskey et al. 2017).
        policy: ``(obs, privileged state) -> action``: what the env executes instead of the expert's
            action (clipped to ``[-1, 1]``), each step still recording the expert's action as its label
            (DAgger, Ross et al. 2011). The expert must label any state (:attr:`Expert.labels_any_state`);
            the episode also ends at a simulator warning, as an evaluation episode does.
        plan_steps: With ``plan_steps > 1``, each step also records the expert's noise-free plan from its
            state (:func:`expert_plan`): the action chunk a chunked policy (DP, ACT) should learn there.
            Along a noisy demo the expert's *next labels* answer noise that has not happened yet; its
            plan from each state does not. The expert must label any state.
    """
    if action_noise < 0:
        raise ValueError(f"action_noise must be >= 0, got {action_noise}")
    if plan_steps < 0:
        raise ValueError(f"plan_steps must be >= 0, got {plan_steps}")
    if policy is not None and not expert.labels_any_state:
        raise ValueError(f"{type(expert).__name__} cannot label the states of another policy (labels_any_state is false)")
    if plan_steps > 1 and not expert.labels_any_state:
        raise ValueError(f"{type(expert).__name__} cannot plan from the states it visits (labels_any_state is false)")
    rng = np.random.default_rng([seed, NOISE_STREAM]) if action_noise > 0 else None
    obs, info = env.reset(seed=seed)
    expert.reset(env)
    base = env.unwrapped
    while True:
        state, agent_pos = base.privileged_state(), base.agent_pos()
        action = np.asarray(expert(obs, info), np.float32)
        plan = expert_plan(env, expert, action, info, plan_steps) if plan_steps > 1 else None
        executed = action if policy is None else np.clip(np.asarray(policy(obs, state), np.float32), -1.0, 1.0)
        if rng is not None:
            executed = np.clip(executed + rng.normal(0.0, action_noise, action.shape), -1.0, 1.0).astype(np.float32)
        next_obs, reward, terminated, truncated, info = env.step(executed)
        yield ExpertStep(obs, state, action, float(reward), info, agent_pos, plan)
        obs = next_obs
        if info["is_success"] or terminated or truncated or (policy is not None and info["physics_warnings"] > 0):
            return
