"""The demo store: expert demonstrations kept losslessly with each step's privileged state.

Layout under ``$H2R_HOME/demos/``::

    <env-id>/<key>/meta.json           what the demos were recorded with (cameras, size, expert, ...)
    <env-id>/<key>/index.json          seed -> {sha256, length, success}
    <env-id>/<key>/episode_000003.npz  one episode (np.savez_compressed, lossless)

``key`` hashes everything but the seeds, so asking for more demos reuses the ones already there and a
killed recording resumes at the first missing seed. :class:`Episode` is the one reader and writer of
the episode file; :class:`DemoSet` the one writer of an entry's index (recording and importing both
go through it). Each episode file holds, for ``T`` steps,
``pixels/<camera>`` uint8 ``(T, S, S, 3)`` (the observation *before* each action), ``agent_pos``
``(T, n)``, ``state`` ``(T, d)``, ``actions`` ``(T, a)``, ``rewards`` ``(T,)``, ``success`` ``(T,)``
(``info["is_success"]`` after each action), ``subgoals`` ``(T, k)`` and ``physics_warnings`` ``(T,)``;
demos recorded with expert plans also ``plans`` ``(T, P, a)`` (the expert's noise-free next ``P``
actions from each step's state, NaN past a plan's end: :func:`h2r_envs.experts.base.expert_plan`).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import H2RError
from h2r_base.progress import progress_bar
from h2r_base.storage import atomic_save_npz, atomic_write_json, config_hash, file_lock, file_sha256, h2r_home
from h2r_envs.experts import run_expert

STORE_VERSION = 1


class DemoFileError(H2RError):
    """A demo episode file that is truncated, corrupted or changed since it was indexed."""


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
    plans: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def succeeded(self) -> bool:
        return bool(self.success.any())

    def training_labels(self) -> dict[str, np.ndarray]:
        """What a policy trains on beside its inputs: ``agent_pos``, ``actions`` and, where recorded,
        the expert's ``plans``."""
        out = {"agent_pos": self.agent_pos, "actions": self.actions}
        if self.plans is not None:
            out["plans"] = self.plans
        return out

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
        if self.plans is not None:
            out["plans"] = self.plans
        return out

    @classmethod
    def from_file(cls, path: Path, sha256: str = "") -> Episode:
        """Load an episode file; with ``sha256`` (its index entry), the file must still match it.

        Raises:
            DemoFileError: the file is missing, unreadable or not the one indexed (one line naming it).
        """
        fix = "delete it and rerun to record it again"
        if sha256 and Path(path).is_file() and file_sha256(path) != sha256:
            raise DemoFileError(f"demo episode {path} does not match its index (changed or truncated); {fix}")
        try:
            return cls._read(path, sha256)
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as err:
            raise DemoFileError(f"demo episode {path} is not readable ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}); {fix}") from None

    @classmethod
    def _read(cls, path: Path, sha256: str) -> Episode:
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
                plans=z["plans"] if "plans" in z.files else None,
            )


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _read_index(path: Path) -> dict[str, dict[str, Any]] | None:
    """An entry's ``index.json`` (``{}`` if there is none); ``None`` if it is not a readable index."""
    if not path.exists():
        return {}
    index = _read_json(path)
    if not isinstance(index, dict):
        return None
    return index if all(k.isdigit() and isinstance(v, dict) and "sha256" in v for k, v in index.items()) else None


@dataclass
class DemoSet:
    """The episodes of one demo-store entry for a list of seeds."""

    env_id: str
    directory: Path
    meta: dict[str, Any]
    seeds: list[int]
    index: dict[str, dict[str, Any]]

    @classmethod
    def open(cls, directory: Path, meta: dict[str, Any], seeds: list[int] | None = None) -> DemoSet:
        """The entry at ``directory`` (created, with ``meta.json``, if new) and its index so far.

        An index that is not readable (cut short, not a mapping of seeds) is dropped: the episode files
        beside it are adopted again (:meth:`adopt_unindexed`) as recording asks for their seeds."""
        directory.mkdir(parents=True, exist_ok=True)
        if _read_json(directory / "meta.json") != meta:  # a cached entry is only read
            atomic_write_json(directory / "meta.json", meta)
        index = _read_index(directory / "index.json")
        return cls(meta["env_id"], directory, meta, list(seeds or []), {} if index is None else index)

    @classmethod
    def from_directory(cls, directory: Path) -> DemoSet:
        """An existing entry with every indexed seed.

        Raises:
            DemoFileError: its index is not readable (named, with the command that rebuilds it).
        """
        meta = json.loads((Path(directory) / "meta.json").read_text())
        index_path = Path(directory) / "index.json"
        index = _read_index(index_path)
        if index is None:
            raise DemoFileError(f"demo index {index_path} is not readable (cut short or not a mapping of seeds); "
                                f"rerun the command that recorded {meta.get('env_id', 'these demos')} to rebuild it")
        return cls(meta["env_id"], Path(directory), meta, sorted(int(s) for s in index), index)

    def episode_path(self, seed: int) -> Path:
        return self.directory / f"episode_{seed:06d}.npz"

    def episode(self, seed: int) -> Episode:
        return Episode.from_file(self.episode_path(seed), self.index[str(seed)]["sha256"])

    def episodes(self):
        """Yields every episode in seed order (loaded lazily, one at a time)."""
        for seed in self.seeds:
            yield self.episode(seed)

    def write(self, seed: int, episode: Episode, **details: Any) -> None:
        """Store ``episode`` as seed ``seed`` (file, then index entry with ``details``), atomically."""
        path = self.episode_path(seed)
        atomic_save_npz(path, episode.arrays())
        self.add_to_index(seed, file_sha256(path), len(episode), episode.succeeded, **details)

    def add_to_index(self, seed: int, sha256: str, length: int, success: bool, **details: Any) -> None:
        """Index the episode file of ``seed`` (already written) and save the index atomically."""
        self.index[str(seed)] = {"sha256": sha256, "length": int(length), "success": bool(success), **details}
        atomic_write_json(self.directory / "index.json", self.index)

    def adopt_unindexed(self, seed: int) -> bool:
        """Index an episode file written before a kill (file renamed, index not yet updated); one that is
        not readable is removed (and so recorded again)."""
        path = self.episode_path(seed)
        if not path.exists():
            return False
        try:
            ep = Episode.from_file(path)
        except DemoFileError:
            path.unlink(missing_ok=True)
            return False
        self.index[str(seed)] = {"sha256": file_sha256(path), "length": len(ep), "success": ep.succeeded}
        return True

    def missing(self, seeds: list[int]) -> list[int]:
        """The seeds of ``seeds`` that have no episode file to use: an indexed file deleted since (what a
        damaged file's error advises) leaves the index, an unindexed one written before a kill is adopted
        (:meth:`adopt_unindexed`); what is left is to be recorded (the same seed gives the same file)."""
        for s in [s for s in seeds if str(s) in self.index and not self.episode_path(s).is_file()]:
            del self.index[str(s)]
        return [s for s in seeds if str(s) not in self.index and not self.adopt_unindexed(s)]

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

    def meta(self, env_id: str, cameras: tuple[str, ...], image_size: int, lighting: str, made_by: str,
             **extra: Any) -> dict[str, Any]:
        """The key of an entry: what its episodes were made with (``made_by``: the expert, or the import)."""
        return {"store_version": STORE_VERSION, "env_id": env_id, "cameras": list(cameras),
                "image_size": int(image_size), "lighting": lighting, "expert": made_by, **extra}

    def directory(self, meta: dict[str, Any]) -> Path:
        return self.root / meta["env_id"].replace("/", "__") / config_hash(meta)

    def open(self, meta: dict[str, Any], seeds: list[int] | None = None) -> DemoSet:
        """The entry keyed by ``meta`` (see :meth:`DemoSet.open`)."""
        return DemoSet.open(self.directory(meta), meta, seeds)

    def expert_meta(self, env_id: str, *, cameras: tuple[str, ...], image_size: int, lighting: str = "default",
                    env_options: dict[str, Any] | None = None, action_noise: float = 0.0,
                    plan_steps: int = 0) -> dict[str, Any]:
        """The key of the entry :meth:`record` fills with these settings (env options, a non-zero
        action noise and expert plans are part of it)."""
        from h2r_envs import experts

        made = experts.versions(env_id)
        extra: dict[str, Any] = {"env_options": dict(env_options)} if env_options else {}
        if action_noise:
            extra["action_noise"] = float(action_noise)
        if plan_steps:
            extra["plan_steps"] = int(plan_steps)
        if "state" in made:
            extra["state_version"] = made["state"]
        return self.meta(env_id, tuple(cameras), image_size, lighting, made["expert"], **extra)

    def find(self, meta: dict[str, Any]) -> DemoSet | None:
        """The existing entry keyed by ``meta`` with every indexed seed, or ``None`` (nothing is written)."""
        directory = self.directory(meta)
        return DemoSet.from_directory(directory) if (directory / "meta.json").is_file() else None

    def record(
        self,
        env_id: str,
        seeds: list[int],
        *,
        cameras: tuple[str, ...],
        image_size: int,
        lighting: str = "default",
        env_options: dict[str, Any] | None = None,
        max_episode_steps: int | None = None,
        progress: bool = True,
        workers: int = 1,
        action_noise: float = 0.0,
        plan_steps: int = 0,
    ) -> tuple[DemoSet, int]:
        """Record (or reuse) expert demos for ``seeds``.

        ``env_options`` (env constructor options beyond cameras, size and lighting, such as an action
        mode) are part of the entry's key, and so is ``action_noise`` when it is not 0 (noise on the
        executed actions, the expert's actions kept as labels: see
        :func:`h2r_envs.experts.run_expert`), and so is ``plan_steps`` when it is not 0 (each step also
        keeps the expert's plan of that many actions). ``workers > 1`` records the missing episodes in that many
        spawned processes (each with its own env and GL context); the files are the same.

        Returns:
            The demo set and the number of expert steps actually simulated (0 when all were cached).
        """
        import gymnasium as gym

        from h2r_envs import experts

        expert = experts.make(env_id)
        meta = self.expert_meta(env_id, cameras=cameras, image_size=image_size, lighting=lighting,
                                env_options=env_options, action_noise=action_noise, plan_steps=plan_steps)
        directory = self.directory(meta)
        with file_lock(directory.with_name(f".{directory.name}.lock"), "another process is recording these demos"):
            demo_set = self.open(meta, list(seeds))
            missing = demo_set.missing(seeds)
            expert_steps = 0
            kwargs = {**(env_options or {}), "cameras": tuple(cameras), "image_size": image_size, "lighting": lighting}
            if max_episode_steps is not None:
                kwargs["max_episode_steps"] = max_episode_steps
            reused = [s for s in seeds if s not in missing]
            if reused:
                check_first_state(demo_set, reused[0], kwargs)
            if missing:
                bar = progress_bar(total=len(missing), desc=f"demos {env_id}", unit="ep", enabled=progress)
                try:
                    if workers > 1 and len(missing) > 1:
                        expert_steps = _record_in_workers(demo_set, env_id, kwargs, missing, min(workers, len(missing)), bar,
                                                          action_noise, plan_steps)
                    else:
                        env = gym.make(env_id, **kwargs)
                        try:
                            for seed in missing:
                                episode = record_episode(env, expert, seed, action_noise=action_noise,
                                                         plan_steps=plan_steps)
                                expert_steps += len(episode)
                                demo_set.write(seed, episode)
                                bar.update(1)
                        finally:
                            env.close()
                finally:
                    bar.close()
            atomic_write_json(demo_set.directory / "index.json", demo_set.index)
            return demo_set, expert_steps


def check_first_state(demo_set: DemoSet, seed: int, kwargs: dict[str, Any]) -> None:
    """Refuse an entry whose episode ``seed`` does not start where the env now resets to.

    The key holds the expert's and the state's versions, but code changed without a version bump (or
    an entry recorded by uncommitted code) would otherwise train a policy on states the evaluation
    never shows it. One reset in state mode, compared with the episode's first state and proprioception.

    Raises:
        DemoFileError: they differ (one line: the entry, the largest difference, what to do).
    """
    import gymnasium as gym

    ep = demo_set.episode(seed)
    env = gym.make(demo_set.env_id, **{**{k: v for k, v in kwargs.items() if k != "cameras"}, "obs_mode": "state"})
    try:
        env.reset(seed=seed)
        state, agent_pos = env.unwrapped.privileged_state(), env.unwrapped.agent_pos()
    finally:
        env.close()
    for what, now, then in (("state", state, ep.state[0]), ("proprioception", agent_pos, ep.agent_pos[0])):
        gap = np.abs(now - then) if now.shape == then.shape else None
        if gap is None or (gap > 1e-5).any():
            diff = "its size differs" if gap is None else (
                f"by up to {float(gap.max()):.3g} in dims {np.nonzero(gap > 1e-5)[0].tolist()[:8]}")
            raise DemoFileError(f"demos {demo_set.directory}: the first {what} of seed {seed} is not what {demo_set.env_id} "
                                f"resets to now ({diff}): recorded by other code; delete that folder to record them again "
                                f"(and bump the env's state_version or the expert's version if the change was meant)")


_EXPERTS: dict[str, Any] = {}
"""A recording worker's experts, made once per process and env id."""


def _record_job(env, env_id: str, seed: int, path: str, action_noise: float,
                plan_steps: int = 0) -> tuple[int, str, int, bool]:
    """In an env worker (:class:`h2r_eval.envpool.WorkerEnvs` job): record seed ``seed`` into the file
    ``path``; returns what the index keeps."""
    from h2r_envs import experts

    if env_id not in _EXPERTS:
        _EXPERTS[env_id] = experts.make(env_id)
    episode = record_episode(env, _EXPERTS[env_id], seed, action_noise=action_noise, plan_steps=plan_steps)
    atomic_save_npz(Path(path), episode.arrays())
    return seed, file_sha256(Path(path)), len(episode), episode.succeeded


def _record_in_workers(demo_set: DemoSet, env_id: str, kwargs: dict[str, Any], seeds: list[int], workers: int,
                       bar, action_noise: float = 0.0, plan_steps: int = 0) -> int:
    """Record ``seeds`` in ``workers`` env worker processes (the evaluation's pool, one env each); this
    process indexes each file as it lands. Interrupted (Ctrl-C, an error), it starts no further seed and
    stops the workers at once; the episodes indexed so far stay."""
    from h2r_eval.envpool import WorkerEnvs

    steps = 0
    pool = WorkerEnvs(env_id, kwargs, workers, workers, job=_record_job)
    finished = False
    try:
        jobs = ((env_id, seed, str(demo_set.episode_path(seed)), action_noise, plan_steps) for seed in seeds)
        for seed, sha, length, success in pool.imap_unordered(jobs):
            demo_set.add_to_index(seed, sha, length, success)
            steps += length
            bar.update(1)
        finished = True
    finally:
        pool.close(grace=10.0 if finished else 0.0)
    return steps


def record_episode(env, expert, seed: int, *, action_noise: float = 0.0, policy=None, plan_steps: int = 0) -> Episode:
    """One expert episode from ``reset(seed=seed)`` (see :func:`h2r_envs.experts.run_expert`; with
    ``policy``, the policy's actions run and the expert's are the labels).

    Each step's observation (before the action), the privileged state, the expert's action and the
    outcome are kept. An env made with ``obs_mode="state"`` gives an episode without pixels.
    """
    cams = env.unwrapped.cameras if env.unwrapped.obs_mode != "state" else ()
    frames: dict[str, list[np.ndarray]] = {c: [] for c in cams}
    agent_pos, states, actions, rewards, success, subgoals, warnings, plans = [], [], [], [], [], [], [], []
    names = env.unwrapped.task_spec.subgoals
    for step in run_expert(env, expert, seed, action_noise=action_noise, policy=policy, plan_steps=plan_steps):
        for c in cams:
            frames[c].append(step.obs["pixels"][c])
        agent_pos.append(step.agent_pos)
        states.append(step.state)
        actions.append(step.action)
        rewards.append(step.reward)
        success.append(step.info["is_success"])
        subgoals.append([step.info["subgoals"][n] for n in names])
        warnings.append(step.info["physics_warnings"])
        if step.plan is not None:
            plans.append(step.plan)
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
        plans=np.stack(plans) if plans else None,
    )
