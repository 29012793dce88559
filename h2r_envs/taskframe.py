"""Task-frame views of a privileged state vector: what can be regressed from pixels.

A suite's ``privileged_state`` may carry velocities (which one frame does not show) and quaternions
(whose sign is arbitrary: ``q`` and ``-q`` are one rotation, and a simulator may flip between them).
:meth:`h2r_envs.core.H2REnv.task_frame` maps a batch of such vectors to the quantities a frame does
determine; the helpers here are what suites build it from.
"""

from __future__ import annotations

import numpy as np

#: ``(i, j)`` pairs of the upper triangle of a 4x4 matrix, in row order: the 10 entries of ``q q^T``.
_UPPER = [(i, j) for i in range(4) for j in range(i, 4)]


def quaternion_outer(q: np.ndarray) -> np.ndarray:
    """The 10 distinct entries of ``q q^T`` for unit quaternions ``q`` ``(..., 4)`` (any component order).

    ``q q^T`` is the same for ``q`` and ``-q``, continuous in ``q`` and one-to-one on rotations (the
    rotation matrix is a linear function of it), so it is a regression target without sign flips.
    Zero rows (an absent object's padding) map to zeros.
    """
    q = np.asarray(q, np.float32)
    return np.stack([q[..., i] * q[..., j] for i, j in _UPPER], axis=-1)
