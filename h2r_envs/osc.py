"""End-effector pose targets through robosuite's OSC pose controller (shared by the Panda suites).

robosuite's delta action moves the end-effector by up to 5 cm and 0.5 rad per control step at
``|a| = 1``. :func:`pose_action` turns a target pose into that action as a proportional step --
position error / 2 cm and the axis-angle of ``R_target R^T`` / 0.2 rad, clipped to ``[-1, 1]`` --
which the experts and the RLBench suite's keyframe controller both use.
"""

from __future__ import annotations

import math

import numpy as np

#: Position error (m) and rotation error (rad) that map to a full-scale action.
POS_GAIN, ROT_GAIN = 0.02, 0.2


def rotvec(r: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix."""
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = math.acos(cos)
    if angle < 1e-6:
        return np.zeros(3)
    if angle > math.pi - 1e-4:  # near 180 degrees R = 2 k k^T - I: k from the largest column of (R + I) / 2
        m = (r + np.eye(3)) / 2.0
        column = m[:, int(np.argmax(np.diag(m)))]
        return column / np.linalg.norm(column) * angle
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (2.0 * math.sin(angle))
    return axis * angle


def from_rotvec(v: np.ndarray) -> np.ndarray:
    """Rotation matrix of an axis-angle vector (Rodrigues)."""
    angle = float(np.linalg.norm(v))
    if angle < 1e-9:
        return np.eye(3)
    k = np.asarray(v, np.float64) / angle
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * kx @ kx


def rz(a: float) -> np.ndarray:
    """Rotation by ``a`` about the world z axis."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw(r: np.ndarray) -> float:
    """The heading of a rotation matrix's x axis in the world's xy plane."""
    return math.atan2(r[1, 0], r[0, 0])


def wrap(a: float, period: float) -> float:
    """``a`` wrapped into ``[-period/2, period/2)``."""
    return (a + period / 2.0) % period - period / 2.0


def pose_action(target: np.ndarray, rot: np.ndarray, grip: float, pos: np.ndarray,
                current_rot: np.ndarray, *, straight: bool = False) -> tuple[np.ndarray, float, float]:
    """robosuite's 7-D delta action towards ``(target, rot)`` from ``(pos, current_rot)``.

    With ``straight`` the position part is scaled down as a whole instead of clipped per axis, so the
    end-effector heads straight for the target (what pushing along a path needs).
    Returns ``(action, position error (m), rotation error (rad))``.
    """
    err = np.asarray(target) - np.asarray(pos)
    rot_err = rotvec(rot @ current_rot.T)
    step = err / POS_GAIN
    step = step / max(1.0, float(np.abs(step).max())) if straight else np.clip(step, -1, 1)
    a = np.concatenate([step, np.clip(rot_err / ROT_GAIN, -1, 1), [grip]])
    return a.astype(np.float32), float(np.linalg.norm(err)), float(np.linalg.norm(rot_err))
