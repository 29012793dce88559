"""An offline PushT expert: sampling-based pushing on a private copy of the pymunk scene.

At each decision the expert reads the block pose and agent position (privileged state), then
simulates candidate pushes on its own gym-pusht instance and executes the best one through
``env.step``:

* candidates: 34 contact points along the T's outline x push lengths x push directions (the
  outward normal, or turned by a slant); the agent steps back from the block, goes round it at a
  safe radius, lines up 17 px off the contact point and pushes;
* score: a pose error (position + 50 px/rad of angle) while far from the target, the env's own
  coverage once close (coverage is not monotone in the pose at the pixel level);
* simulating a candidate first clears pymunk's cached contacts (agent moved away, block placed,
  tiny steps, agent placed) and starts from the real bodies' velocities -- the block glides on after
  a push, since nothing brakes it; stale contacts or a resting block corrupt the predictions.

Deterministic per seed; no randomness of its own.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from h2r_envs.experts.base import Expert

GOAL = np.array([256.0, 256.0, np.pi / 4])
SUBSTEPS, DT, KP, KV = 10, 0.01, 100.0, 20.0
WORKSPACE = 512.0


def _wrap(a: float) -> float:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _rot(t: float) -> np.ndarray:
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s], [s, c]])


def _edges() -> list[tuple[np.ndarray, np.ndarray]]:
    """Contact points on the T's outline (body frame) with outward normals."""
    pts = []

    def edge(a, b, n, normal):
        for k in range(n):
            t = (k + 0.5) / n
            pts.append((np.array(a, float) + t * (np.array(b, float) - np.array(a, float)), np.array(normal, float)))

    edge((-60, 0), (60, 0), 8, (0, -1))
    edge((-60, 0), (-60, 30), 2, (-1, 0))
    edge((60, 0), (60, 30), 2, (1, 0))
    edge((-60, 30), (-15, 30), 3, (0, 1))
    edge((15, 30), (60, 30), 3, (0, 1))
    edge((-15, 30), (-15, 120), 6, (-1, 0))
    edge((15, 30), (15, 120), 6, (1, 0))
    edge((-15, 120), (15, 120), 2, (0, 1))
    return pts


EDGES = _edges()


def _interp(a: np.ndarray, b: np.ndarray, step: float) -> list[np.ndarray]:
    n = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
    return [a + (b - a) * (k + 1) / n for k in range(n)]


def _pose_error(p: np.ndarray) -> float:
    return float(np.linalg.norm(p[:2] - GOAL[:2]) + 50.0 * abs(_wrap(p[2] - GOAL[2])))


def plan_push(agent: np.ndarray, block: np.ndarray, contact: np.ndarray, normal: np.ndarray, push: float,
              slant: float = 0.0, travel: float = 60.0, push_step: float = 10.0) -> list[np.ndarray]:
    """Agent targets (workspace px) for one push: back off, go round, line up, push."""
    r = _rot(float(block[2]))
    c, n = block[:2] + r @ contact, r @ normal
    far, start = c + n * 45.0, c + n * 17.0
    end = start - (_rot(slant) @ n) * push
    centre = block[:2] + r @ np.array([0.0, 45.0])
    pos = agent.copy()
    away = pos - centre
    pos = pos + away / max(np.linalg.norm(away), 1e-6) * 20.0
    acts = [pos.copy()]
    dist = np.linalg.norm(pos - centre)
    if dist < 110:
        out = centre + (pos - centre) / max(dist, 1e-6) * 120.0
        acts += _interp(pos, out, travel)
        pos = out
    a0 = math.atan2(*(pos - centre)[::-1])
    da = _wrap(math.atan2(*(far - centre)[::-1]) - a0)
    if abs(da) > 0.3 and np.linalg.norm(pos - centre) < 160:
        radius = max(float(np.linalg.norm(pos - centre)), 120.0)
        k = max(1, int(abs(da) * radius / travel))
        acts += [centre + radius * np.array([math.cos(a0 + da * i / k), math.sin(a0 + da * i / k)]) for i in range(1, k + 1)]
        pos = acts[-1]
    acts += _interp(pos, far, travel) + _interp(far, start, 10.0) + _interp(start, end, push_step)
    return [np.clip(a, 0.0, WORKSPACE) for a in acts]


class PushTExpert(Expert):
    """See the module docstring. It plans within the task's episode limit."""

    version = "1"

    def __init__(self, spec) -> None:
        super().__init__(spec)
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            from gym_pusht.envs.pusht import PushTEnv

        self.max_steps = spec.max_episode_steps
        self._sim = PushTEnv(obs_type="state")
        self._sim.reset(seed=0)
        self._queue: list[np.ndarray] = []
        self._steps = 0

    def reset(self, env) -> None:
        super().reset(env)
        self._queue, self._steps = [], 0

    def _simulate(self, agent: np.ndarray, block: np.ndarray, targets: list[np.ndarray], velocities) -> np.ndarray:
        sim = self._sim
        agent_vel, block_vel, block_spin = velocities
        sim.agent.position, sim.agent.velocity = (-2000.0, -2000.0), (0.0, 0.0)
        sim.block.position, sim.block.angle = (float(block[0]), float(block[1])), float(block[2])
        sim.block.velocity, sim.block.angular_velocity = (0.0, 0.0), 0.0
        # Drop cached contacts (pymunk keeps arbiters for `collision_persistence` steps) before
        # placing the agent; then start from the real velocities (the block glides: no floor friction).
        for _ in range(sim.space.collision_persistence + 1):
            sim.space.step(1e-6)
        sim.block.position, sim.block.angle = (float(block[0]), float(block[1])), float(block[2])
        sim.block.velocity, sim.block.angular_velocity = block_vel, block_spin
        sim.agent.position, sim.agent.velocity = (float(agent[0]), float(agent[1])), agent_vel
        for a in targets:
            for _ in range(SUBSTEPS):
                p, v = sim.agent.position, sim.agent.velocity
                sim.agent.velocity = (v.x + (KP * (a[0] - p.x) - KV * v.x) * DT, v.y + (KP * (a[1] - p.y) - KV * v.y) * DT)
                sim.space.step(DT)
        return np.array([sim.block.position.x, sim.block.position.y, sim.block.angle])

    def _replan(self) -> None:
        env = self.env.pymunk_env
        block = np.array([env.block.position.x, env.block.position.y, env.block.angle])
        agent = np.array([env.agent.position.x, env.agent.position.y])
        velocities = (tuple(env.agent.velocity), tuple(env.block.velocity), float(env.block.angular_velocity))
        e0 = _pose_error(block)
        fine = e0 <= 12
        pushes = (30.0, 60.0) if e0 > 40 else (10.0, 25.0) if not fine else (2.0, 4.0, 8.0, 14.0)
        slants = (-0.4, 0.0, 0.4) if not fine else (-0.5, 0.0, 0.5)
        best: tuple[float, list[np.ndarray]] | None = None
        self._sim.goal_pose = GOAL
        for contact, normal in EDGES:
            for push in pushes:
                for slant in slants:
                    targets = plan_push(agent, block, contact, normal, push, slant)
                    if self._steps + len(targets) > self.max_steps:
                        continue
                    final = self._simulate(agent, block, targets, velocities)
                    score = (1.0 - self._sim._get_coverage()) * 100.0 if fine else _pose_error(final)
                    score += (0.02 if fine else 0.1) * len(targets)
                    if best is None or score < best[0]:
                        best = (score, targets)
        self._queue = list(best[1]) if best else [agent.copy()]

    def act(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        if not self._queue:
            self._replan()
        self._steps += 1
        target = self._queue.pop(0)
        return (target / (WORKSPACE / 2) - 1.0).astype(np.float32)
