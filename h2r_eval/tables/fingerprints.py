"""Whether runs may stand side by side: the same stack, assets, demos and evaluation seeds.

Two runs of one table (or leaderboard section) conflict when their package versions differ, when
they simulated a task from different asset files, evaluated it on different seeds, or trained on
different demo sets recorded under the same demo key (a row that changes its demos on purpose --
another demo lighting, another action mode -- has another key and is not compared).
"""

from __future__ import annotations

from typing import Any


def _facts(run: dict[str, Any]) -> list[tuple[str, str, Any]]:
    """``(what, which, value)`` facts of one run that every other run must share."""
    fp, cfg = run.get("fingerprints", {}), run["config"]
    facts = [("version", name, v) for name, v in fp.get("packages", {}).items()]
    facts += [("asset hash", env, h) for env, h in fp.get("assets", {}).items()]
    facts += [("evaluation seeds", env, seeds) for env, seeds in cfg.get("eval_seeds", {}).items()]
    keys = fp.get("demo_keys", {})
    facts += [("demo set", f"{env} ({keys.get(env, '?')})", h) for env, h in fp.get("demos", {}).items()]
    return facts


def fingerprint_conflicts(runs: list[dict[str, Any]]) -> tuple[list[str], set[str]]:
    """The conflicts between ``runs`` (one line each) and the ids of the runs involved."""
    seen: dict[tuple[str, str], dict[str, list[str]]] = {}
    for run in runs:
        for what, which, value in _facts(run):
            seen.setdefault((what, which), {}).setdefault(repr(value), []).append(run["run_id"])
    conflicts, marked = [], set()
    for (what, which), values in seen.items():
        if len(values) > 1:
            ids = sorted(i for group in values.values() for i in group)
            conflicts.append(f"{what}{' of ' + which if which else ''} differs between {', '.join(ids)}")
            marked |= set(ids)
    return conflicts, marked
