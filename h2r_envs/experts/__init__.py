"""Offline experts: ``h2r_envs.experts.make(env_id)`` returns a scripted policy for that task.

An expert is bound to the env it controls with :meth:`Expert.reset` after every ``env.reset``; it
then maps ``(obs, info)`` to an action and acts only through ``env.step``. It may read the env's
privileged state (``env.unwrapped.privileged_state()``), never write it. Each task's spec names its
expert class (``TaskSpec.expert``); the class lives in the suite's folder.
"""

from __future__ import annotations

from h2r_base.plugins import resolve
from h2r_envs.experts.base import Expert, ExpertStep, run_expert
from h2r_envs.specs import get_spec

__all__ = ["Expert", "ExpertStep", "make", "run_expert", "versions"]


def make(env_id: str) -> Expert:
    """The expert of ``env_id``.

    Raises:
        UnknownNameError: for an id that is not registered.
    """
    spec = get_spec(env_id)
    return resolve(spec.expert)(spec)


def versions(env_id: str) -> dict[str, str]:
    """What cached demos and results of ``env_id`` must not be reused across: the expert's class and
    :attr:`~Expert.version`, and the env's :attr:`~h2r_envs.core.H2REnv.state_version` where it is not
    the first (so that keys made before it existed stay the same)."""
    spec = get_spec(env_id)
    expert = resolve(spec.expert)
    out = {"expert": f"{expert.__name__}/{expert.version}"}
    state = getattr(resolve(spec.entry_point), "state_version", "1")
    if state != "1":
        out["state"] = state
    return out
