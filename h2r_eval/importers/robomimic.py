"""Importing robomimic HDF5 files into the demo store (format ``robomimic``).

:func:`import_file` reads robomimic's HDF5 layout::

    data                     attrs: env_args (JSON), total
    data/demo_<i>            attrs: model_file (MJCF XML), num_samples
    data/demo_<i>/actions    (N, A)     A: the task's action space (7 for robosuite's OSC_POSE arm + gripper)
    data/demo_<i>/states     (N, 1 + nq + nv)   robosuite's flattened MuJoCo state before each action
    data/demo_<i>/rewards    (N,)   dones (N,)   obs/..., next_obs/... (not needed: we re-render)

For each demo it loads the demo's own model (asset paths rewritten to this robosuite install by
robosuite's ``edit_model_xml``), sets every recorded state and re-renders the observation at our
camera settings -- what robomimic's ``dataset_states_to_obs`` does -- and replays the actions from
the first state to report how far the simulation drifts from the recorded states. Success comes
from the file's reward / done signal. The episodes land in the demo store under a key naming the
file's sha256, so the same file imports once.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import ConfigError
from h2r_base.progress import progress_bar
from h2r_base.storage import file_sha256
from h2r_envs.specs import all_specs, get_spec
from h2r_eval.data import DemoSet, DemoStore, Episode

FORMAT = "robomimic"


@dataclass
class DemoReport:
    """What importing one demo found."""

    name: str
    length: int
    success: bool
    max_drift: float
    """Largest absolute difference between replayed and recorded ``[qpos, qvel]`` over the demo."""
    final_drift: float
    """The same at the last step."""


def _demo_names(data) -> list[str]:
    names = [k for k in data if k.startswith("demo_")]
    return sorted(names, key=lambda k: int(k.split("_", 1)[1]) if k.split("_", 1)[1].isdigit() else k)


def _open(path: Path, spec):
    """The open HDF5 file, its ``env_args`` (checked against the task) and its demo names."""
    import h5py

    from h2r_envs.robomimic.robosuite_setup import check_env_args

    if FORMAT not in spec.datasets:
        importable = [s.env_id for s in all_specs() if FORMAT in s.datasets]
        raise ConfigError(f"robomimic files import into {', '.join(importable)}, not {spec.env_id}")
    if not path.is_file():
        raise ConfigError(f"no such file: {path}")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise ConfigError(f"{path} is not an HDF5 file ({e})") from None
    try:
        if "data" not in f or "env_args" not in f["data"].attrs:
            raise ConfigError(f"{path} is not in robomimic's layout (no data group with env_args)")
        env_args = json.loads(f["data"].attrs["env_args"])
        check_env_args(env_args, spec.task)
        names = _demo_names(f["data"])
        if not names:
            raise ConfigError(f"{path} holds no demo_* groups")
    except BaseException:
        f.close()
        raise
    return f, env_args, names


def describe(path: str | Path, env_id: str) -> dict:
    """What a run trained on this file records: ``{"format", "sha256", "demos"}`` (its demo count).

    Raises:
        ConfigError: as :func:`import_file`, before anything is imported.
    """
    path = Path(path)
    f, _, names = _open(path, get_spec(env_id))
    f.close()
    return {"format": FORMAT, "sha256": file_sha256(path), "demos": len(names)}


def import_file(path: str | Path, env_id: str, *, cameras: tuple[str, ...] | None = None,
                image_size: int | None = None, store: DemoStore | None = None, n: int | None = None,
                progress: bool = True) -> tuple[DemoSet, list[DemoReport]]:
    """Import a robomimic HDF5 file (its first ``n`` demos) into the demo store for ``env_id``; see the
    module docstring. Demos already imported at these settings are kept, not re-rendered.

    Raises:
        ConfigError: the file is missing or not in robomimic's layout, or was recorded for another
            task, robot or controller.
    """
    import gymnasium as gym

    spec = get_spec(env_id)
    path = Path(path)
    cameras = tuple(cameras or spec.default_cameras)
    image_size = int(image_size or 84)
    store = store or DemoStore()
    f, env_args, names = _open(path, spec)
    with f:
        names = names[:n] if n is not None else names
        sha = file_sha256(path)
        meta = store.meta(env_id, cameras, image_size, "default", f"robomimic-import/{sha[:16]}",
                          source={"format": FORMAT, "sha256": sha, "env_version": env_args.get("env_version")})
        demo_set = store.open(meta, list(range(len(names))))
        reports = []
        todo = [(seed, name) for seed, name in enumerate(names) if str(seed) not in demo_set.index]
        if todo:
            env = gym.make(env_id, cameras=cameras, image_size=image_size)
            try:
                for seed, name in progress_bar(todo, desc=f"import {path.name}", unit="demo", enabled=progress):
                    episode, report = _import_demo(env.unwrapped, f["data"][name], name, seed,
                                                   int(env.action_space.shape[0]))
                    demo_set.write(seed, episode, source_demo=name, max_drift=report.max_drift,
                                   final_drift=report.final_drift)
                    reports.append(report)
            finally:
                env.close()
    done = {r.name for r in reports}
    for seed, name in enumerate(names):  # the ones imported before, from their index entries
        if name not in done:
            entry = demo_set.index[str(seed)]
            reports.insert(seed, DemoReport(name, entry["length"], entry["success"], entry.get("max_drift", 0.0),
                                            entry.get("final_drift", 0.0)))
    return demo_set, reports


def _import_demo(base, demo, name: str, seed: int, action_dim: int) -> tuple[Episode, DemoReport]:
    for key in ("actions", "states"):
        if key not in demo:
            raise ConfigError(f"{name} has no '{key}' dataset")
    if "model_file" not in demo.attrs:
        raise ConfigError(f"{name} has no model_file attribute")
    actions = np.asarray(demo["actions"], np.float32)
    states = np.asarray(demo["states"], np.float64)
    rewards = np.asarray(demo["rewards"], np.float32) if "rewards" in demo else np.zeros(len(actions), np.float32)
    dones = np.asarray(demo["dones"], bool) if "dones" in demo else np.zeros(len(actions), bool)
    if len(states) != len(actions) or actions.ndim != 2 or actions.shape[1] != action_dim:
        raise ConfigError(f"{name}: expected N states and N x {action_dim} actions (the task's action space), "
                          f"got {states.shape} and {actions.shape}")
    base.load_model_xml(demo.attrs["model_file"])
    if states.shape[1] != len(base.flat_state()):
        raise ConfigError(f"{name}: states have {states.shape[1]} entries but the demo's model needs "
                          f"{len(base.flat_state())}")
    # Re-render every recorded state at our camera settings.
    frames: dict[str, list[np.ndarray]] = {c: [] for c in base.cameras}
    agent_pos, priv, subgoals = [], [], []
    names: tuple[str, ...] = ()
    for t, s in enumerate(states):
        base.set_flat_state(s)
        if t == 0:
            base.mark_episode_start()
        for c, img in base.render_pixels().items():
            frames[c].append(img)
        agent_pos.append(base.agent_pos())
        priv.append(base.privileged_state())
        info = base.evaluate_state()
        names = names or tuple(info["subgoals"])
        subgoals.append([info["subgoals"][n] for n in names])
    # subgoals are stored "after each action": the state one step later (the last one repeats)
    subgoals = subgoals[1:] + subgoals[-1:]
    # Replay the actions from the first state and compare with the recorded ones.
    base.set_flat_state(states[0], reset_controllers=True)
    rs = base.robosuite_env
    drifts = []
    for t, a in enumerate(actions[:-1]):
        rs.step(a.astype(np.float64))
        drifts.append(float(np.abs(base.flat_state()[1:] - states[t + 1][1:]).max()))
    success = (rewards > 0) | dones
    episode = Episode(
        seed=seed, pixels={c: np.stack(v) for c, v in frames.items()}, agent_pos=np.stack(agent_pos).astype(np.float32),
        state=np.stack(priv).astype(np.float32), actions=actions, rewards=rewards, success=success,
        subgoals=np.asarray(subgoals, bool).reshape(len(actions), len(names)), subgoal_names=names,
        physics_warnings=np.zeros(len(actions), np.int32))
    return episode, DemoReport(name, len(actions), bool(success.any()), max(drifts, default=0.0),
                               drifts[-1] if drifts else 0.0)


def write_robomimic(path: str | Path, env_id: str, episodes: list[dict[str, Any]]) -> Path:
    """Write demos in robomimic's HDF5 layout (what robomimic's data collection produces).

    Each episode dict holds ``model_file`` (XML), ``states`` ``(N, D)``, ``actions`` ``(N, 7)``,
    ``rewards`` ``(N,)``, ``dones`` ``(N,)`` and optionally ``obs`` ``{key: (N, ...)}``. Used by the
    tests and by ``h2r-eval demos export`` users who want robomimic-format files.
    """
    import h5py

    from h2r_envs.robomimic.robosuite_setup import env_args

    spec = get_spec(env_id)
    path = Path(path)
    with h5py.File(path, "w") as f:
        data = f.create_group("data")
        total = 0
        for i, ep in enumerate(episodes):
            g = data.create_group(f"demo_{i}")
            g.attrs["model_file"] = ep["model_file"]
            g.attrs["num_samples"] = len(ep["actions"])
            for key in ("states", "actions", "rewards", "dones"):
                g.create_dataset(key, data=np.asarray(ep[key]))
            for key, value in (ep.get("obs") or {}).items():
                g.create_dataset(f"obs/{key}", data=np.asarray(value))
            total += len(ep["actions"])
        data.attrs["total"] = total
        data.attrs["env_args"] = json.dumps(env_args(spec.task))
        mask = f.create_group("mask")
        mask.create_dataset("train", data=np.array([f"demo_{i}" for i in range(len(episodes))], dtype="S"))
    return path
