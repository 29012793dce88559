"""The LEAP hand as a robosuite gripper: our MJCF (``h2r_envs/assets/leap_hand``) behind robosuite's
``GripperModel`` interface, registered under the name ``LeapHand``.

Action: 16 joint targets in ``[-1, 1]``, one per actuator in the model's order (index, middle, ring:
MCP flexion, MCP rotation, PIP, DIP; thumb: CMC, axial, MCP, IP); robosuite's ``GRIP`` controller
maps each onto its actuator's control range (the joint's range). The thumb's geoms are robosuite's
"left finger", the other fingers' its "right finger", so robosuite's ``_check_grasp`` asks for the
thumb and a finger on the object.
"""

from __future__ import annotations

from importlib import resources

import numpy as np

FINGERS = ("if", "mf", "rf")
JOINTS = tuple(f"{f}_{j}" for f in FINGERS for j in ("mcp", "rot", "pip", "dip")) + (
    "th_cmc", "th_axl", "th_mcp", "th_ipl")
#: The open posture (rad, joint order as :data:`JOINTS`): fingers straight, the thumb swung under the palm.
OPEN_POSTURE = np.array([0.0, 0.0, 0.0, 0.0] * 3 + [0.9, 0.0, 0.0, 0.0])


def asset_path() -> str:
    return str(resources.files("h2r_envs") / "assets" / "leap_hand" / "leap_hand.xml")


_CLASS = None


def leap_hand_class():
    """The ``LeapHand`` gripper class, registered with robosuite on first use."""
    global _CLASS
    if _CLASS is not None:
        return _CLASS
    from robosuite.models.grippers import register_gripper
    from robosuite.models.grippers.gripper_model import GripperModel

    class LeapHand(GripperModel):
        """A 16-DoF LEAP hand (our MJCF); see the module docstring."""

        def __init__(self, idn=0):
            super().__init__(asset_path(), idn=idn)

        def format_action(self, action):
            action = np.asarray(action, np.float64)
            assert len(action) == self.dof, f"the LEAP hand takes {self.dof} joint targets, got {len(action)}"
            return np.clip(action, -1.0, 1.0)

        @property
        def init_qpos(self):
            return OPEN_POSTURE.copy()

        @property
        def dof(self):
            return len(JOINTS)

        @property
        def _important_geoms(self):
            fingers = [f"{f}_{part}_col" for f in FINGERS for part in ("middle", "distal")]
            thumb = ["th_middle_col", "th_distal_col"]
            return {"left_finger": thumb, "right_finger": fingers, "left_fingerpad": thumb, "right_fingerpad": fingers}

    _CLASS = register_gripper(LeapHand)
    return _CLASS


def joint_targets(posture: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The ``[-1, 1]`` action of a posture (rad) for joints with ranges ``low .. high``."""
    return np.clip(2.0 * (np.asarray(posture) - low) / (high - low) - 1.0, -1.0, 1.0)
