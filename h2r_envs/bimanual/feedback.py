"""The memoryless state-feedback experts (:mod:`h2r_envs.experts.feedback`) bound to the dual-arm
replicas: two arms by name (:data:`~h2r_envs.bimanual.layout.ARMS`), the parts of the task's scene."""

from __future__ import annotations

import numpy as np

from h2r_envs.bimanual.layout import ARMS
from h2r_envs.experts.feedback import CARRY_Z, CLOSED, FAST, OPEN, SLOW, Command, StateFeedback

__all__ = ["CARRY_Z", "CLOSED", "FAST", "OPEN", "SLOW", "Command", "FeedbackExpert"]


class FeedbackExpert(StateFeedback):
    """A dual-arm task's state-feedback expert; a subclass says per arm what to do in :meth:`command`."""

    version = "2"
    arms = ARMS

    def eef(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        return self.env.eef_pose(arm)

    def home_pose(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        return self.env.home_pose(arm)

    def pos(self, name: str) -> np.ndarray:
        return self._rs.part_pos(name)

    def holds(self, arm: str, name: str) -> bool:
        return bool(self._rs.grasped(arm, name))

    def closure(self, arm: str) -> float:
        """See :meth:`BimanualEnv.finger_closure <h2r_envs.bimanual.env.BimanualEnv.finger_closure>`."""
        return float(self.env.finger_closure(arm))

    def in_frame(self, name: str, point: np.ndarray) -> np.ndarray:
        """``point`` (world) in part ``name``'s frame."""
        return self._rs.part_rot(name).T @ (np.asarray(point) - self.pos(name))
