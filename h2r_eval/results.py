"""Result files: ``results/runs/<run-id>.json``, one per run, schema-versioned.

A run is one encoder x suite x policy x preset over its tasks and training seeds; its id is a hash of
that configuration (encoder fingerprint included). The file is rewritten atomically after every
finished evaluation episode (the cell is marked ``partial`` until its last one) and every finished
(task, training seed) cell, so a killed run resumes where it stopped without redoing or losing an
episode. Counter ``eval_episodes`` counts the episodes actually run.
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import importlib.util
import json
import os
import platform
import sys
from functools import cache, lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError
from h2r_base.storage import atomic_write_json, config_hash, file_lock
from h2r_eval import numerics

#: 2: per-task ``cameras``, ``preset_settings``, ``policy_settings``, ``eval_seeds`` and ``demo_seeds``
#: in the configuration, per-task asset hashes in the fingerprints.
SCHEMA_VERSION = 2
RESULTS_DIR = Path("results")
#: Recorded in every result file, beside the packages that hold the run's task assets.
TRACKED_PACKAGES = ("h2r", "torch", "numpy", "gymnasium", "mujoco", "timm", "lerobot", "stable-baselines3")


def now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def package_versions(specs=()) -> dict[str, str]:
    """Versions of :data:`TRACKED_PACKAGES` and of every package the tasks ``specs`` take assets from."""
    out = {}
    owners = metadata.packages_distributions()
    asset_packages = [
        dist for spec in specs for a in spec.assets for dist in owners.get(a.partition(":")[0], [a.partition(":")[0]])
    ]
    for name in dict.fromkeys([*TRACKED_PACKAGES, *asset_packages]):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


#: Files under an asset folder that the simulator never reads: documentation and Python caches.
NOT_ASSETS = (".md", ".txt", ".pyc")


def asset_hash(spec) -> str:
    """sha256 over the simulator asset files a task declares (``TaskSpec.assets``: paths and bytes).

    In a declared folder, documentation and caches beside the models (:data:`NOT_ASSETS`) are left
    out, so editing an asset folder's README does not invalidate results; a declared file always
    counts."""
    return _hash_assets(spec.assets)


def _package_dir(package: str) -> Path:
    """A package's folder, found without importing it (robosuite prints notices on import)."""
    found = importlib.util.find_spec(package)
    if found is None or not found.submodule_search_locations:
        raise ConfigError(f"asset package '{package}' is not installed")
    return Path(next(iter(found.submodule_search_locations)))


@cache
def _hash_assets(assets: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for asset in assets:
        package, _, relative = asset.partition(":")
        root = _package_dir(package) / relative
        if not root.exists():
            raise ConfigError(f"asset {asset} does not exist ({root})")
        h.update(asset.encode())
        for p in sorted(root.rglob("*")) if root.is_dir() else [root]:
            if p.is_file() and not (root.is_dir() and (p.suffix in NOT_ASSETS or "__pycache__" in p.parts)):
                h.update(str(p.relative_to(root) if root.is_dir() else p.name).encode())
                h.update(p.read_bytes())
    return h.hexdigest()


@cache
def _proc_cpuinfo() -> str:
    """``/proc/cpuinfo``, read once per process (every cell's :func:`machine` asks); ``""`` where absent."""
    try:
        return Path("/proc/cpuinfo").read_text()
    except OSError:
        return ""


def cpuinfo_fields(cpuinfo: str | None = None) -> dict[str, str]:
    """The first processor's ``key: value`` lines of ``/proc/cpuinfo`` (or of ``cpuinfo``); ``{}`` where
    there is none."""
    text = _proc_cpuinfo() if cpuinfo is None else cpuinfo
    lines = text.split("\n\n")[0].splitlines()
    return {k.strip(): v.strip() for k, v in (line.split(":", 1) for line in lines if ":" in line)}


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; :func:`platform.processor` elsewhere)."""
    return cpuinfo_fields().get("model name") or platform.processor() or platform.machine()


#: The vector extensions named in a CPU's id, widest first (``/proc/cpuinfo`` flags).
ISA_FLAGS = (("avx512f", "AVX512"), ("avx2", "AVX2"), ("avx", "AVX"), ("sse4_2", "SSE4.2"))


def cpu_id(cpuinfo: str | None = None) -> str:
    """The CPU's family, model and widest vector extension (``/proc/cpuinfo``), e.g. ``family 26 model 2
    AVX512``; ``""`` where unknown.

    A virtual machine often shows one model name for several generations ("AMD EPYC"), and a pinned
    kernel set (``--numerics portable``) makes ``torch_cpu_capability`` the same on all of them, while
    code outside torch's dispatch still picks by the CPU (docs/reproducibility.md): this tells them apart."""
    fields = cpuinfo_fields(cpuinfo)
    flags = set(fields.get("flags", "").split())
    isa = next((name for flag, name in ISA_FLAGS if flag in flags), "")
    parts = ([f"family {fields['cpu family']}"] if "cpu family" in fields else []) \
        + ([f"model {fields['model']}"] if "model" in fields else []) + ([isa] if isa else [])
    return " ".join(parts)


def machine() -> dict[str, Any]:
    """What a cell's floating-point results depend on beside the pinned stack: CPU, kernels, threads.

    torch picks its CPU kernels by the instruction set it finds (``cpu_capability``: AVX2, AVX512,
    ...), and the number of threads changes the order of its reductions; both change the last bits of
    a float, which training can amplify into another policy."""
    import torch

    return {
        "cpu_model": cpu_model(),
        "cpu_id": cpu_id(),
        "cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "torch_deterministic_algorithms": torch.are_deterministic_algorithms_enabled(),
        "cuda": torch.cuda.is_available(),
        "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
        **numerics.effective(),
    }


def run_id(config: dict[str, Any]) -> str:
    """``<encoder>-<suite>-<policy>-<preset>-<hash>`` from the run configuration."""
    return f"{config['encoder']}-{config['suite']}-{config['policy']}-{config['preset']}-{config_hash(config, 10)}"


class RunRecord:
    """One result file, loaded if it exists (to resume), saved atomically."""

    def __init__(self, config: dict[str, Any], results_dir: Path = RESULTS_DIR):
        #: (inode, mtime, size) of the file as this record last wrote it: a save re-reads it only if
        #: another process replaced it since (the per-episode saves of a lone run read nothing)
        self._written: tuple[int, int, int] | None = None
        self.id = run_id(config)
        self.path = Path(results_dir) / "runs" / f"{self.id}.json"
        if self.path.exists():
            try:
                self.data = json.loads(self.path.read_text())
            except (json.JSONDecodeError, UnicodeDecodeError) as err:
                raise ConfigError(f"result file {self.path} is not valid JSON ({err}); move it away to run the "
                                  "cell again (nothing was changed)") from None
            if not isinstance(self.data, dict) or not isinstance(self.data.get("results"), dict):
                raise ConfigError(f"result file {self.path} has no 'results' object; move it away to run the "
                                  "cell again (nothing was changed)")
        else:
            self.data = {
                "schema_version": SCHEMA_VERSION,
                "run_id": self.id,
                "created": now(),
                "config": config,
                "fingerprints": {},
                "counters": {"expert_steps": 0, "frames_encoded": 0, "eval_frames_encoded": 0, "eval_episodes": 0},
                "results": {},
                "timings": {},
                "complete": False,
            }

    def cell(self, env_id: str, seed: int) -> dict[str, Any] | None:
        """The (possibly partial) cell of one task and training seed."""
        return self.data["results"].get(env_id, {}).get(str(seed))

    def has(self, env_id: str, seed: int) -> bool:
        """Whether the cell is finished (a partial one is resumed)."""
        cell = self.cell(env_id, seed)
        return cell is not None and not cell.get("partial", False)

    def add_cell(self, env_id: str, seed: int, cell: dict[str, Any]) -> None:
        self.data["results"].setdefault(env_id, {})[str(seed)] = cell

    def add_episode(self, env_id: str, seed: int, episode: dict[str, Any], **cell_fields: Any) -> None:
        """Append one finished evaluation episode to a partial cell and save at once."""
        cell = self.data["results"].setdefault(env_id, {}).setdefault(str(seed), {"partial": True, "episodes": []})
        cell.update(cell_fields)
        cell["episodes"].append(episode)
        self.count(eval_episodes=1)
        self.save()

    def count(self, **counts: int) -> None:
        for k, v in counts.items():
            self.data["counters"][k] = self.data["counters"].get(k, 0) + int(v)

    def time(self, **seconds: float) -> None:
        for k, v in seconds.items():
            self.data["timings"][k] = round(self.data["timings"].get(k, 0.0) + float(v), 3)

    def note_peak_rss(self) -> None:
        """Record this process's peak resident memory (MiB) in ``resources``: the largest over resumes."""
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
        res = self.data.setdefault("resources", {})
        res["peak_rss_mib"] = round(max(res.get("peak_rss_mib", 0.0), peak), 1)

    def _lock(self):
        return file_lock(self.path.with_name(f".{self.path.stem}.lock"), "another process is saving this result file")

    def refresh(self) -> None:
        """Take in the cells another process (a second run of the same configuration) saved since."""
        with self._lock():
            self._merge_disk()

    def _stamp(self) -> tuple[int, int, int] | None:
        try:
            st = self.path.stat()
        except OSError:
            return None
        return st.st_ino, st.st_mtime_ns, st.st_size

    def _merge_disk(self) -> None:
        if self._written is not None and self._stamp() == self._written:
            return  # the file is still the one this record wrote last: nothing to take in
        try:
            disk = json.loads(self.path.read_text())["results"]
        except (OSError, ValueError, KeyError, TypeError):
            return  # none yet, or not readable: ours stands
        if not isinstance(disk, dict):
            return
        for env_id, cells in disk.items():
            ours = self.data["results"].setdefault(env_id, {})
            for seed, theirs in (cells.items() if isinstance(cells, dict) else ()):
                mine = ours.get(seed)
                if mine is None or (mine.get("partial") and (not theirs.get("partial")
                                                            or len(theirs.get("episodes", [])) > len(mine["episodes"]))):
                    ours[seed] = theirs

    def save(self) -> None:
        """Write the file atomically, keeping the cells another process saved meanwhile (under a lock)."""
        with self._lock():
            self._merge_disk()
            self.data["updated"] = now()
            atomic_write_json(self.path, self.data)
            self._written = self._stamp()


SCHEMA_PATH = Path(__file__).with_name("schemas") / "result.schema.json"


@lru_cache(maxsize=1)
def result_schema() -> dict[str, Any]:
    """The result file's JSON schema (``h2r_eval/schemas/result.schema.json``)."""
    return json.loads(SCHEMA_PATH.read_text())


def result_problem(data: Any) -> str | None:
    """What makes ``data`` not a valid result (the first field off the schema, or an evaluation seed
    counted twice in one cell), or ``None``."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(result_schema())
    error = next(iter(sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))), None)
    if error is not None:
        return f"{'/'.join(str(p) for p in error.absolute_path) or '(top level)'}: {error.message}"
    for env_id, cells in data["results"].items():
        for seed, cell in cells.items():
            seeds = [e["seed"] for e in cell["episodes"]]
            if len(set(seeds)) != len(seeds):
                return (f"results/{env_id}/{seed}: {len(seeds) - len(set(seeds))} evaluation episodes repeat a seed "
                        "(one episode per training seed and evaluation seed)")
    return None


def load_runs(results_dir: Path = RESULTS_DIR, *, warn=None) -> list[dict[str, Any]]:
    """Every result file under ``results_dir/runs`` of this schema version, oldest first.

    A file that is not a valid result (unreadable, off the schema, an episode counted twice) is left
    out and named in one line to ``warn`` (default: stderr), with what recovers it; the others load."""
    warn = warn or (lambda line: print(line, file=sys.stderr))
    runs: list[dict[str, Any]] = []
    problem: str | None
    for p in sorted((Path(results_dir) / "runs").glob("*.json")):
        try:
            data = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
            problem = f"not valid JSON ({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})"
        else:
            if isinstance(data, dict) and data.get("schema_version") not in (None, SCHEMA_VERSION):
                continue  # another schema version: not this harness's to read
            problem = result_problem(data)
        if problem is not None:
            warn(f"[h2r-eval] skipping result file {p}: {problem}; move it away, or rerun its command to write it "
                 "again")
            continue
        runs.append(data)
    return sorted(runs, key=lambda d: d.get("created", ""))


def finished_cells(run: dict[str, Any], env_id: str) -> dict[str, dict[str, Any]]:
    """The finished cells of one task, by training seed."""
    return {seed: cell for seed, cell in run["results"].get(env_id, {}).items() if not cell.get("partial")}


def best_evaluation(cell: dict[str, Any], metric: str | None = None) -> tuple[int, list[dict]]:
    """The epoch (``-1``: final) and episodes of a training seed's best evaluation: the final policy's or
    one of its periodic ``checkpoints``, by success rate (or the mean of episode ``metric``)."""
    def value(episodes):
        return sum(e[metric or "success"] for e in episodes) / len(episodes)

    options = [(-1, cell["episodes"])] + [(c["epoch"], c["episodes"]) for c in cell.get("checkpoints", [])]
    return max(options, key=lambda o: value(o[1]))


def task_outcomes(run: dict[str, Any], env_id: str) -> tuple[int, int]:
    """``(successes, episodes)`` pooled over the run's finished training-seed cells for one task."""
    k = n = 0
    for cell in finished_cells(run, env_id).values():
        k += sum(bool(e["success"]) for e in cell["episodes"])
        n += len(cell["episodes"])
    return k, n
