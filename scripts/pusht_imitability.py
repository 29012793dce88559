"""Is a PushT expert imitable from the state? A state-feedback law, and an MLP that clones it.

``docs/VALIDITY.md`` (PushT) reports what this measures. The expert the suite uses
(``h2r_envs/pusht/expert.py``) plays a committed plan open-loop, so its action at a state depends on
a plan the state does not show. This script holds the alternative that was tried -- a feedback law
that picks its action from the current state alone -- and checks whether a state-conditioned MLP
learns it:

* the law: the block's pose error gives a desired velocity at each of 32 contact points on the T's
  outline; the agent goes to the best-aligned contact (minus a cost for the path there, so the
  contact it is lined up at wins), straight or round the block when the T is in the way, and
  pushes along that velocity;
* ``--expert-only``: the law's PushT score (mean max coverage) on held-out seeds, with ``--noise``
  px of Gaussian noise on every executed action;
* otherwise: record ``--demos`` episodes (seeds 0..), optionally with ``--noise`` on the executed
  action (clean labels), fit a 3x256 MLP (MSE, Adam 1e-3, batch 256, ``--steps``) on the state
  (angle as sin / cos) to the law's targets (``--relative``: target minus agent position), and
  roll it out on evaluation seeds 100000..;
* ``--soft T``: the contact choice as a softmax at temperature ``T`` over the contacts' scores, the
  target their weighted mean (0, the default: the argmax) -- a law continuous in the state.

``TORCH_THREADS`` (default 2) caps the MLP's threads.

    python scripts/pusht_imitability.py --expert-only [--noise 10]
    python scripts/pusht_imitability.py --demos 200 --steps 15000 --relative [--min-push 12 --min-close 10] [--soft 2]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from h2r_envs.pusht.expert import EDGES, GOAL, _rot, _wrap

COM = np.array([0.0, 45.0])  # the T's centre of mass in its body frame (gym-pusht's add_tee)
K_ROT, K_PATH, V_CAP = 5.0, 0.15, 80.0
LANE, APPROACH, FAR, R_ROUND = 8.0, 17.0, 45.0, 105.0
NAV_STEP, PUSH_GAIN, PUSH_MAX, CONE = 40.0, 0.5, 25.0, 0.6


class FeedbackLaw:
    """The agent's next target (workspace px) as a function of agent position and block pose only."""

    def __init__(self, min_push: float = 3.0, min_close: float = 0.0, one_way: bool = False, soft: float = 0.0):
        self.min_push, self.min_close, self.one_way, self.soft = min_push, min_close, one_way, soft

    @staticmethod
    def _blocked(a: np.ndarray, b: np.ndarray, block: np.ndarray, margin: float = 18.0) -> bool:
        t = np.linspace(0.0, 1.0, max(2, int(np.linalg.norm(b - a) / 4)))[:, None]
        q = (a + t * (b - a) - block[:2]) @ _rot(block[2])
        x, y = q[:, 0], q[:, 1]
        bar = (np.abs(x) < 60 + margin) & (y > -margin) & (y < 30 + margin)
        stem = (np.abs(x) < 15 + margin) & (y > 30 - margin) & (y < 120 + margin)
        return bool((bar | stem).any())

    def _route(self, agent, far, com, block):
        if not self._blocked(agent, far, block):
            return float(np.linalg.norm(far - agent)), None
        ra, rf = agent - com, far - com
        a0 = math.atan2(ra[1], ra[0])
        da = _wrap(math.atan2(rf[1], rf[0]) - a0)
        if self.one_way:
            da %= 2 * math.pi
        return abs(da) * R_ROUND + abs(np.linalg.norm(ra) - R_ROUND) + abs(np.linalg.norm(rf) - R_ROUND), (a0, da)

    def __call__(self, agent: np.ndarray, block: np.ndarray) -> np.ndarray:
        cands = self._candidates(agent, block)
        if not cands:
            return agent.copy()
        if self.soft <= 0:
            return self._target(agent, block, max(cands, key=lambda c: c[0]))
        scores = np.array([c[0] for c in cands])
        w = np.exp((scores - scores.max()) / self.soft)
        w /= w.sum()
        keep = w > 1e-3
        targets = np.array([self._target(agent, block, c) for c, k in zip(cands, keep) if k])
        return (w[keep, None] * targets).sum(0) / w[keep].sum()

    def _candidates(self, agent: np.ndarray, block: np.ndarray) -> list:
        p, rot = block[:2], _rot(block[2])
        com = p + rot @ COM
        e = GOAL[:2] + _rot(GOAL[2]) @ COM - com
        dth = _wrap(GOAL[2] - block[2])
        cands = []
        for cb, nb in EDGES:
            c, n = p + rot @ cb, rot @ nb
            r = c - com
            v = e + K_ROT * dth * np.array([-r[1], r[0]])
            speed = float(np.linalg.norm(v))
            if speed < 1e-6:
                continue
            d = v / speed
            align, far = float(-d @ n), c + n * FAR
            if align < 0.3 or not (10.0 <= far[0] <= 502.0 and 10.0 <= far[1] <= 502.0):
                continue
            s = c + n * APPROACH
            u = float((agent - s) @ n)
            w = float(np.linalg.norm((agent - s) - u * n))
            in_lane = w < LANE and -8.0 <= u <= FAR + 5.0
            length = u if in_lane else self._route(agent, far, com, block)[0] + FAR
            score = align * min(speed, V_CAP) - K_PATH * max(length, 0.0)
            cands.append((score, n, d, s, speed, u, in_lane, far))
        return cands

    def _target(self, agent: np.ndarray, block: np.ndarray, cand) -> np.ndarray:
        com = block[:2] + _rot(block[2]) @ COM
        _, n, d, s, speed, u, in_lane, far = cand
        if in_lane:
            if u > 3.0:
                return agent - n * max(min(u, NAV_STEP), self.min_close) - ((agent - s) - u * n)
            f = -n
            turn = float(np.clip(math.atan2(f[0] * d[1] - f[1] * d[0], f @ d), -CONE, CONE))
            return agent + (_rot(turn) @ f) * float(np.clip(speed * PUSH_GAIN, self.min_push, PUSH_MAX))
        _, arc = self._route(agent, far, com, block)
        if arc is None:
            step = far - agent
            dist = float(np.linalg.norm(step))
            return agent + (step if dist < NAV_STEP else step / dist * NAV_STEP)
        a0, da = arc
        ra = float(np.linalg.norm(agent - com))
        if ra < R_ROUND - 5.0:
            return com + (agent - com) / max(ra, 1e-6) * (R_ROUND + 5.0)
        if abs(da) < NAV_STEP / R_ROUND:
            return far
        a = a0 + math.copysign(NAV_STEP / R_ROUND, da)
        return com + R_ROUND * np.array([math.cos(a), math.sin(a)])


def _state(env) -> np.ndarray:
    s = env.unwrapped.pymunk_env
    return np.array([s.agent.position.x, s.agent.position.y, s.block.position.x, s.block.position.y, s.block.angle])


def _features(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, np.float32)
    return np.concatenate([x[..., :4] / 256 - 1, np.sin(x[..., 4:5]), np.cos(x[..., 4:5])], -1)


def _episode(env, seed: int, choose) -> float:
    env.reset(seed=seed)
    best = 0.0
    for _ in range(300):
        target = np.clip(choose(_state(env)), 0.0, 512.0)
        _, _, _, _, info = env.step((target / 256 - 1).astype(np.float32))
        best = max(best, info["coverage"])
        if info["is_success"]:
            break
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--expert-only", action="store_true", help="score the law itself")
    ap.add_argument("--demos", type=int, default=50)
    ap.add_argument("--steps", type=int, default=5000, help="optimiser steps")
    ap.add_argument("--noise", type=float, default=0.0, help="px of Gaussian noise on executed actions")
    ap.add_argument("--relative", action="store_true", help="fit target minus agent position")
    ap.add_argument("--min-push", type=float, default=3.0)
    ap.add_argument("--min-close", type=float, default=0.0)
    ap.add_argument("--one-way", action="store_true", help="always go round the block anticlockwise")
    ap.add_argument("--soft", type=float, default=0.0,
                    help="softmax temperature over the contacts' scores (0: argmax); the target is their weighted mean")
    ap.add_argument("--episodes", type=int, default=25, help="evaluation seeds 100000..")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import gymnasium as gym
    import torch

    import h2r_envs  # noqa: F401  (registers the ids)

    torch.set_num_threads(int(os.environ.get("TORCH_THREADS", "2")))
    torch.manual_seed(0)
    env = gym.make("h2r/PushT-PushT-v0", obs_mode="state")
    law = FeedbackLaw(args.min_push, args.min_close, args.one_way, args.soft)
    rng = np.random.default_rng(0)
    eval_seeds = range(100_000, 100_000 + args.episodes)
    if args.expert_only:
        scores = [_episode(env, s, lambda x: law(x[:2], x[2:]) + rng.normal(0, args.noise, 2)) for s in eval_seeds]
        print(f"law: score {np.mean(scores):.3f}, {sum(c > 0.95 for c in scores)}/{len(scores)} reach 95%")
        return
    xs, ys = [], []
    for seed in range(args.demos):
        env.reset(seed=seed)
        for _ in range(300):
            x = _state(env)
            target = np.clip(law(x[:2], x[2:]), 0.0, 512.0)
            xs.append(x)
            ys.append(target / 256 - 1 - ((x[:2] / 256 - 1) if args.relative else 0.0))
            executed = np.clip(target + rng.normal(0, args.noise, 2), 0.0, 512.0) if args.noise else target
            _, _, _, _, info = env.step((executed / 256 - 1).astype(np.float32))
            if info["is_success"]:
                break
    f, y = torch.tensor(_features(np.array(xs))), torch.tensor(np.array(ys, np.float32))
    net = torch.nn.Sequential(torch.nn.Linear(6, 256), torch.nn.ReLU(), torch.nn.Linear(256, 256), torch.nn.ReLU(),
                              torch.nn.Linear(256, 256), torch.nn.ReLU(), torch.nn.Linear(256, 2))
    opt = torch.optim.Adam(net.parameters(), 1e-3)
    t0 = time.perf_counter()
    for _ in range(args.steps):
        idx = torch.randint(0, len(f), (256,))
        loss = ((net(f[idx]) - y[idx]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    train_s = time.perf_counter() - t0

    def policy(x):
        with torch.no_grad():
            out = net(torch.tensor(_features(x))[None])[0].numpy()
        return (out + ((x[:2] / 256 - 1) if args.relative else 0.0) + 1) * 256

    scores = [_episode(env, s, policy) for s in eval_seeds]
    print(f"{args.demos} demos ({len(f)} frames), {args.steps} steps in {train_s:.0f} s, final loss {loss.item():.5f}: "
          f"score {np.mean(scores):.3f}, {sum(c > 0.95 for c in scores)}/{len(scores)} reach 95%")


if __name__ == "__main__":
    main()
