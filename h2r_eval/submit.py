"""``h2r-eval submit RESULT.json``: add a result file made elsewhere, after checking it.

The file must validate against the published JSON Schema of the result format
(``h2r_eval/schemas/result.schema.json``), name its tasks by registered ids, use the canonical
evaluation seeds, carry this install's asset hashes for its tasks (it simulated the same scenes), and
have the id its configuration hashes to. It is then copied to ``results/runs/<run id>.json``; a file of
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
    if data["run_id"] != run_id(cfg):
        raise ConfigError(f"{source}: run_id: {data['run_id']} is not the id its config hashes to ({run_id(cfg)})")


def submit(path: str | Path, results_dir: Path = RESULTS_DIR) -> Path:
    """Check ``path`` and copy it into ``results_dir/runs``; returns where it went.

    Raises:
        ConfigError: unreadable, invalid (the field named), or clashing with a different file of its id.
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ConfigError(f"{path}: not a readable JSON file ({err})") from None
    check_result(data, str(path))
    target = Path(results_dir) / "runs" / f"{data['run_id']}.json"
    if target.exists() and json.loads(target.read_text()) != data:
        raise ConfigError(f"{target} already holds another file of run {data['run_id']}; nothing written")
    atomic_write_json(target, data)
    return target
