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
    facts.append(("training device", "", "+".join(sorted(run_devices(run))) or "cpu"))
    return facts


def run_devices(run: dict[str, Any]) -> set[str]:
    """``cpu`` / ``cuda``: where its cells' networks ran (cells recorded before ``--device``: ``cpu``).

    A cell trained on a GPU and one trained on a CPU are not the same draw at all (other kernels, other
    reductions), so a table refuses to pair them unless ``--allow-mismatch``."""
    kinds = set()
    for cells in run.get("results", {}).values():
        for cell in cells.values():
            for key in ("machine", "eval_machine"):
                if isinstance(cell.get(key), dict):
                    kinds.add(str(cell[key].get("device") or "cpu").partition(":")[0])
    return kinds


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


#: What of a cell's ``machine`` record decides its floating-point results (see docs/reproducibility.md).
NUMERICS_FIELDS = ("cpu_model", "cpu_id", "torch_cpu_capability", "torch_threads", "torch_deterministic_algorithms", "cuda",
                   "numerics", "device")


def numerics_class(machine: dict[str, Any]) -> str:
    """One line naming a machine's numerics: CPU (with its family, model and vector extension where the
    record has them), torch's kernel set, threads, deterministic flag, CUDA and the numerics mode
    (``native`` where the record predates the modes)."""
    m = {k: machine.get(k) for k in NUMERICS_FIELDS}
    mode = m["numerics"] or "native"
    return (f"{m['cpu_model'] or '?'}{' (' + m['cpu_id'] + ')' if m['cpu_id'] else ''}"
            f" {m['torch_cpu_capability'] or '?'}, {m['torch_threads']} threads"
            + ("" if m["torch_deterministic_algorithms"] else ", nondeterministic") + (", CUDA" if m["cuda"] else "")
            + ("" if mode == "native" else f", {mode} numerics")
            + ("" if (m["device"] or "cpu") == "cpu" else f", on {m['device']}"))


def run_numerics(run: dict[str, Any]) -> set[str]:
    """The numerics classes its cells were trained and evaluated on (:func:`numerics_class`)."""
    out = set()
    for cells in run.get("results", {}).values():
        for cell in cells.values():
            out |= {numerics_class(cell[k]) for k in ("machine", "eval_machine") if isinstance(cell.get(k), dict)}
    return out


def numerics_conflicts(runs: list[dict[str, Any]]) -> tuple[list[str], set[str]]:
    """Runs whose cells come from different CPU classes or numerics settings: marked, never refused.

    The same cell trained on two such machines is two draws of the training noise, so a paired test
    between them still pairs the evaluation seeds but no longer holds the rest fixed."""
    by_class: dict[str, list[str]] = {}
    for run in runs:
        for c in run_numerics(run):
            by_class.setdefault(c, []).append(run["run_id"])
    if len(by_class) < 2:
        return [], set()
    line = "; ".join(f"{c}: {', '.join(sorted(ids))}" for c, ids in sorted(by_class.items()))
    return [f"cells from different CPU classes or numerics ({line})"], {i for ids in by_class.values() for i in ids}
