"""The demo store: expert demonstrations kept losslessly with each step's privileged state.

Layout under ``$H2R_HOME/demos/``::

    <env-id>/<key>/meta.json           what the demos were recorded with (cameras, size, expert, ...)
    <env-id>/<key>/index.json          seed -> {sha256, length, success}
    <env-id>/<key>/episode_000003.npz  one episode (np.savez_compressed, lossless)

``key`` hashes everything but the seeds, so asking for more demos reuses the ones already there and a
killed recording resumes at the first missing seed. Each episode file holds, for ``T`` steps,
``pixels/<camera>`` uint8 ``(T, S, S, 3)`` (the observation *before* each action), ``agent_pos``
``(T, n)``, ``state`` ``(T, d)``, ``actions`` ``(T, a)``, ``rewards`` ``(T,)``, ``success`` ``(T,)``
(``info["is_success"]`` after each action), ``subgoals`` ``(T, k)`` and ``physics_warnings`` ``(T,)``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from h2r_eval.storage import atomic_save_npz, atomic_write_json, config_hash, file_sha256, h2r_home

STORE_VERSION = 1


@dataclass
class Episode:
    """One recorded episode (arrays as stored; see the module docstring for shapes)."""

    seed: int
    pixels: dict[str, np.ndarray]
    agent_pos: np.ndarray
    state: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    success: np.ndarray
    subgoals: np.ndarray
    subgoal_names: tuple[str, ...]
    physics_warnings: np.ndarray
    sha256: str = ""

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def succeeded(self) -> bool:
        return bool(self.success.any())

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays written to the episode file."""
        out = {f"pixels/{c}": v for c, v in self.pixels.items()}
        out.update(
            agent_pos=self.agent_pos,
            state=self.state,
            actions=self.actions,
            rewards=self.rewards,
            success=self.success,
            subgoals=self.subgoals,
            subgoal_names=np.array(self.subgoal_names, dtype=np.str_),
            physics_warnings=self.physics_warnings,
            seed=np.array(self.seed, dtype=np.int64),
        )
        return out

    @classmethod
    def from_file(cls, path: Path, sha256: str = "") -> Episode:
        with np.load(path, allow_pickle=False) as z:
            pixels = {k.split("/", 1)[1]: z[k] for k in z.files if k.startswith("pixels/")}
            return cls(
                seed=int(z["seed"]),
                pixels=pixels,
                agent_pos=z["agent_pos"],
                state=z["state"],
                actions=z["actions"],
                rewards=z["rewards"],
                success=z["success"],
                subgoals=z["subgoals"],
                subgoal_names=tuple(str(s) for s in z["subgoal_names"]),
                physics_warnings=z["physics_warnings"],
                sha256=sha256,
            )


@dataclass
class DemoSet:
    """The episodes of one demo-store entry for a list of seeds."""

    env_id: str
    directory: Path
    meta: dict[str, Any]
    seeds: list[int]
    index: dict[str, dict[str, Any]]

    def episode_path(self, seed: int) -> Path:
        return self.directory / f"episode_{seed:06d}.npz"

    def episode(self, seed: int) -> Episode:
        return Episode.from_file(self.episode_path(seed), self.index[str(seed)]["sha256"])

    def episodes(self):
        """Yields every episode in seed order (loaded lazily, one at a time)."""
        for seed in self.seeds:
            yield self.episode(seed)

    def successful_seeds(self) -> list[int]:
        return [s for s in self.seeds if self.index[str(s)]["success"]]

    @property
    def fingerprint(self) -> str:
        """sha256-based hash of the store key and every episode file in this set."""
        return config_hash({"key": self.meta, "episodes": [self.index[str(s)]["sha256"] for s in self.seeds]}, 32)


class DemoStore:
    """Records and loads expert demos under ``root`` (default ``$H2R_HOME/demos``)."""

    def __init__(self, root: Path | None = None):
        self.root = Path(root) if root is not None else h2r_home() / "demos"

    def _meta(self, env_id: str, cameras: tuple[str, ...], image_size: int, lighting: str) -> dict[str, Any]:
        from h2r_envs import experts

        expert = experts.make(env_id)
        return {
            "store_version": STORE_VERSION,
            "env_id": env_id,
            "cameras": list(cameras),
            "image_size": int(image_size),
            "lighting": lighting,
            "expert": f"{type(expert).__name__}/{expert.version}",
        }

    def directory(self, meta: dict[str, Any]) -> Path:
        return self.root / meta["env_id"].replace("/", "__") / config_hash(meta)

    def record(
        self,
        env_id: str,
        seeds: list[int],
        *,
        cameras: tuple[str, ...],
        image_size: int,
        lighting: str = "default",
        max_episode_steps: int | None = None,
        progress: bool = True,
    ) -> tuple[DemoSet, int]:
        """Record (or reuse) expert demos for ``seeds``.

        Returns:
            The demo set and the number of expert steps actually simulated (0 when all were cached).
        """
        import gymnasium as gym

        from h2r_envs import experts

        meta = self._meta(env_id, tuple(cameras), image_size, lighting)
        directory = self.directory(meta)
        directory.mkdir(parents=True, exist_ok=True)
        atomic_write_json(directory / "meta.json", meta)
        index = self._read_index(directory)
        demo_set = DemoSet(env_id, directory, meta, list(seeds), index)
        missing = []
        for seed in seeds:
            if str(seed) in index:
                continue
            path = demo_set.episode_path(seed)
            if path.exists():  # written before a kill, index not yet updated
                ep = Episode.from_file(path)
                index[str(seed)] = {"sha256": file_sha256(path), "length": len(ep), "success": ep.succeeded}
            else:
                missing.append(seed)
        expert_steps = 0
        if missing:
            kwargs = {"cameras": tuple(cameras), "image_size": image_size, "lighting": lighting}
            if max_episode_steps is not None:
                kwargs["max_episode_steps"] = max_episode_steps
            env = gym.make(env_id, **kwargs)
            expert = experts.make(env_id)
            try:
                bar = tqdm(missing, desc=f"demos {env_id}", unit="ep", disable=not progress, leave=False)
                for seed in bar:
                    episode = record_episode(env, expert, seed)
                    expert_steps += len(episode)
                    path = demo_set.episode_path(seed)
                    atomic_save_npz(path, episode.arrays())
                    index[str(seed)] = {"sha256": file_sha256(path), "length": len(episode), "success": episode.succeeded}
                    atomic_write_json(directory / "index.json", index)
            finally:
                env.close()
        atomic_write_json(directory / "index.json", index)
        return demo_set, expert_steps

    @staticmethod
    def _read_index(directory: Path) -> dict[str, dict[str, Any]]:
        path = directory / "index.json"
        return json.loads(path.read_text()) if path.exists() else {}


def record_episode(env, expert, seed: int) -> Episode:
    """Run ``expert`` on ``env`` from ``reset(seed=seed)`` until success or truncation.

    The expert acts only through ``env.step``; each step's observation (before the action), the
    privileged state and the outcome are kept.
    """
    obs, info = env.reset(seed=seed)
    expert.reset(env)
    base = env.unwrapped
    cams = base.cameras
    frames: dict[str, list[np.ndarray]] = {c: [] for c in cams}
    agent_pos, states, actions, rewards, success, subgoals, warnings = [], [], [], [], [], [], []
    names = tuple(info["subgoals"])
    while True:
        for c in cams:
            frames[c].append(obs["pixels"][c])
        agent_pos.append(obs["agent_pos"])
        states.append(base.privileged_state())
        action = expert(obs, info)
        obs, reward, terminated, truncated, info = env.step(action)
        actions.append(np.asarray(action, np.float32))
        rewards.append(reward)
        success.append(info["is_success"])
        subgoals.append([info["subgoals"][n] for n in names])
        warnings.append(info["physics_warnings"])
        if info["is_success"] or terminated or truncated:
            break
    return Episode(
        seed=seed,
        pixels={c: np.stack(v) for c, v in frames.items()},
        agent_pos=np.stack(agent_pos).astype(np.float32),
        state=np.stack(states).astype(np.float32),
        actions=np.stack(actions),
        rewards=np.asarray(rewards, np.float32),
        success=np.asarray(success, bool),
        subgoals=np.asarray(subgoals, bool).reshape(len(actions), len(names)),
        subgoal_names=names,
        physics_warnings=np.asarray(warnings, np.int32),
    )
