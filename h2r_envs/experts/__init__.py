"""Offline experts: ``h2r_envs.experts.make(env_id)`` returns a scripted policy for that task.

An expert is bound to the env it controls with :meth:`Expert.reset` after every ``env.reset``; it
then maps ``(obs, info)`` to an action and acts only through ``env.step``. It may read the env's
privileged state (``env.unwrapped.privileged_state()``), never write it.
"""

from __future__ import annotations

from h2r_envs.experts.base import Expert
from h2r_envs.specs import get_spec

__all__ = ["Expert", "make"]


def make(env_id: str) -> Expert:
    """The expert of ``env_id``.

    Raises:
        UnknownNameError: for an id that is not registered.
    """
    spec = get_spec(env_id)
    if spec.suite == "cortexbench":
        from h2r_envs.experts.metaworld import MetaWorldExpert

        return MetaWorldExpert(spec.kwargs["metaworld_name"])
    if spec.suite == "pusht":
        from h2r_envs.experts.pusht import PushTExpert

        return PushTExpert(max_steps=spec.max_episode_steps)
    if spec.suite == "robomimic":
        from h2r_envs.experts.robomimic import RobomimicExpert

        return RobomimicExpert(spec.task)
    raise NotImplementedError(f"no expert for suite {spec.suite}")  # unreachable: every suite has one
