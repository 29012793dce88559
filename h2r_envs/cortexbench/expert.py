"""MetaWorld's own scripted policies as experts for the CortexBench tasks."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert

# MetaWorld's policies warn on every call that their gains saturate; the env clips, as intended.
warnings.filterwarnings("ignore", message=r"Constant\(s\) may be too high", category=UserWarning)


class MetaWorldExpert(Expert):
    """Runs the task's ``metaworld.policies.Sawyer<Name>V3Policy`` on the env's privileged 39-D state."""

    def __init__(self, spec):
        from metaworld import policies

        super().__init__(spec)
        self._policy = getattr(policies, spec.params.policy)()

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        state = self.env.privileged_state().astype(np.float64)
        return np.clip(self._policy.get_action(state), -1.0, 1.0).astype(np.float32)
