"""``h2r-eval submit RESULT.json``: add a result file made elsewhere, after checking it.

The file must validate against the published JSON Schema of the result format
(``h2r_eval/schemas/result.schema.json``), name its tasks by registered ids, use the canonical
evaluation seeds, carry this install's asset hashes for its tasks (it simulated the same scenes), and
have the id its configuration hashes to. Its contents must also mean something: results only for the
configuration's tasks and training seeds, each episode on one of the task's evaluation seeds (at most
once: the schema check), no episode longer than the task allows, finite numbers only, and the file
under :data:`MAX_BYTES`. It is then copied to ``results/runs/<run id>.json``; a file of
that id with other content is never overwritten. Package versions are kept as recorded: tables and the
leaderboard refuse to mix them with other versions unless asked to.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError
from h2r_base.storage import atomic_write_json
from h2r_envs.specs import get_spec
from h2r_eval.results import RESULTS_DIR, asset_hash, result_problem, run_id
from h2r_eval.rollout import eval_seeds

#: The largest result file ``submit`` reads (a paper-preset run with periodic evaluations is ~10 MB).
MAX_BYTES = 64 * 2**20


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _check_meaning(data: dict[str, Any], source: str) -> None:
    """What the schema cannot say: cells of the configuration's tasks and training seeds only, episodes
    on its evaluation seeds, lengths within the task's limit."""
    cfg = data["config"]
    for env_id, cells in data["results"].items():
        if env_id not in cfg["tasks"]:
            raise ConfigError(f"{source}: results/{env_id}: a task the config does not list ({', '.join(cfg['tasks'])})")
        allowed = set(cfg["eval_seeds"].get(env_id, []))
        preset = cfg["preset_settings"].get(env_id) or {}
        limit = max(get_spec(env_id).max_episode_steps, preset.get("max_episode_steps") or 0)
        for seed, cell in cells.items():
            if not seed.isdigit() or int(seed) not in cfg["train_seeds"]:
                raise ConfigError(f"{source}: results/{env_id}/{seed}: not one of the config's training seeds "
                                  f"{cfg['train_seeds']}")
            for i, e in enumerate(cell["episodes"]):
                where = f"{source}: results/{env_id}/{seed}/episodes/{i}"
                if e["seed"] not in allowed:
                    raise ConfigError(f"{where}/seed: {e['seed']} is not one of the task's evaluation seeds")
                if e["length"] > limit:
                    raise ConfigError(f"{where}/length: {e['length']} steps, more than the task allows ({limit})")


def check_result(data: Any, source: str = "result") -> None:
    """Raise :class:`ConfigError` naming the first field of ``data`` that is not a valid result."""
    problem = result_problem(data)
    if problem is not None:
        raise ConfigError(f"{source}: {problem}")
    cfg = data["config"]
    for env_id in cfg["tasks"]:
        spec = get_spec(env_id)
        if cfg["eval_seeds"].get(env_id) != eval_seeds(len(cfg["eval_seeds"].get(env_id, []))):
            raise ConfigError(f"{source}: config/eval_seeds/{env_id}: not the canonical seeds 100000 + i")
        theirs = data["fingerprints"]["assets"].get(env_id)
        if theirs != asset_hash(spec):
            raise ConfigError(f"{source}: fingerprints/assets/{env_id}: {theirs} differs from this install's "
                              f"{asset_hash(spec)} (simulated from other asset files)")
    _check_meaning(data, source)
    if data["run_id"] != run_id(cfg):
        raise ConfigError(f"{source}: run_id: {data['run_id']} is not the id its config hashes to ({run_id(cfg)})")


def submit(path: str | Path, results_dir: Path = RESULTS_DIR) -> Path:
    """Check ``path`` and copy it into ``results_dir/runs``; returns where it went.

    Raises:
        ConfigError: unreadable, invalid (the field named), or clashing with a different file of its id.
    """
    path = Path(path)
    size = path.stat().st_size if path.is_file() else 0
    if size > MAX_BYTES:
        raise ConfigError(f"{path}: {size / 2**20:.0f} MiB, more than a result file can be "
                          f"({MAX_BYTES // 2**20} MiB); nothing read")
    try:
        data = json.loads(path.read_text(), parse_constant=_no_constant)
    except (OSError, ValueError) as err:  # JSONDecodeError is a ValueError
        raise ConfigError(f"{path}: not a readable JSON file ({err})") from None
    check_result(data, str(path))
    target = Path(results_dir) / "runs" / f"{data['run_id']}.json"
    if target.exists() and json.loads(target.read_text()) != data:
        raise ConfigError(f"{target} already holds another file of run {data['run_id']}; nothing written")
    atomic_write_json(target, data)
    return target
