"""Tables of results: the run summary printed by ``h2r-eval``, ``results/LEADERBOARD.md`` and
``results/leaderboard.html``.

A leaderboard row is one configuration: encoder, policy, preset and the protocol (evaluation and demo
lighting, cameras, env options, policy settings that differ from the policy's defaults, training
seeds), so a ``--lighting disturbed`` run and a default run are two rows. The newest run of each
configuration is shown (a re-built encoder keeps its row). Runs of one section must share their
fingerprints (see :mod:`h2r_eval.tables.fingerprints`) unless ``allow_mismatch``, which marks them.
"""

from __future__ import annotations

from collections.abc import Set as AbstractSet
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.errors import ConfigError
from h2r_base.storage import config_hash
from h2r_envs.specs import get_spec
from h2r_eval.results import RESULTS_DIR, best_evaluation, finished_cells, load_runs, task_outcomes
from h2r_eval.stats import (
    MDE_ALPHA,
    MDE_POWER,
    PairedResult,
    detectable,
    iqm,
    paired_test,
    paired_values,
    stratified_bootstrap,
    wilson_interval,
)

MARK = "‡"


def cell_text(k: int, n: int) -> str:
    """``"72.0 [52.4, 85.7]"``: success rate in percent with its Wilson 95% interval."""
    if n == 0:
        return "–"
    lo, hi = wilson_interval(k, n)
    return f"{100 * k / n:.1f} [{100 * lo:.1f}, {100 * hi:.1f}]"


def metric_means(run: dict[str, Any], env_id: str) -> dict[str, float]:
    """Per metric the task declares (``TaskSpec.metrics``), its mean over the run's episodes, by label.

    PushT's is Diffusion Policy's score: the mean over episodes of the maximum coverage reached.
    """
    episodes = [e for cell in finished_cells(run, env_id).values() for e in cell["episodes"]]
    out = {}
    for metric in get_spec(env_id).metrics:
        values = [e[metric.name] for e in episodes if metric.name in e]
        if values:
            out[metric.label] = sum(values) / len(values)
    return out


BEST_NOTE = ("best of N evaluations: R3M's and CortexBench's rule, the highest success of the periodic evaluations "
             "during training and the final one (same evaluation seeds), averaged over training seeds; chosen on the "
             "evaluation episodes, so optimistic. The rate, the interval and every paired test are the final policy's.")


def best_over_training(run: dict[str, Any], env_id: str) -> tuple[float, int] | None:
    """R3M's and CortexBench's number: per training seed the highest success of its periodic
    evaluations and the final policy's (same evaluation seeds), averaged over the seeds, in percent,
    with the evaluations per seed; ``None`` for a run without periodic evaluations. Selected on the
    evaluation episodes themselves, so it is optimistic: the final policy's rate is this harness's."""
    best, counts = [], set()
    for cell in finished_cells(run, env_id).values():
        if cell.get("checkpoints"):
            episodes = best_evaluation(cell)[1]
            best.append(sum(bool(e["success"]) for e in episodes) / len(episodes))
            counts.add(len(cell["checkpoints"]) + 1)
    return (100 * float(np.mean(best)), max(counts)) if best else None


def physics_errors(run: dict[str, Any], env_id: str) -> int:
    """Finished episodes of ``env_id`` ended by a simulator instability (counted as failures)."""
    return sum(bool(e.get("physics_error")) for cell in finished_cells(run, env_id).values() for e in cell["episodes"])


def _demo_words(env_ids: list[str], env_options: dict[str, Any]) -> tuple[list[str], dict[str, Any]]:
    """The labels of the demo densities (``TaskSpec.demo_densities``) whose options a run set, and the
    options left over."""
    words, rest = [], dict(env_options)
    densities = get_spec(env_ids[0]).demo_densities if env_ids else {}
    for density in densities.values():
        if density.options and all(rest.get(k, object()) == v for k, v in density.options.items()):
            words.append(density.label)
            for k in density.options:
                rest.pop(k)
    return words, rest


def protocol(run: dict[str, Any]) -> str:
    """What a run's protocol changes from the defaults, in a few words (``""`` for none)."""
    from h2r_eval.policies import get_policy

    cfg, parts = run["config"], []
    if cfg.get("lighting", "default") != "default":
        parts.append(f"eval light {cfg['lighting']}")
    if cfg.get("demo_lighting", "default") != "default":
        parts.append(f"demo light {cfg['demo_lighting']}")
    for source in dict.fromkeys(cfg.get("demo_source", {}).values()):
        fmt, _, sha = source.partition(":")
        parts.append(f"demos {fmt}:{sha[:8]}")
    if rounds := cfg.get("dagger_rounds"):
        parts.append(f"dagger {rounds} round{'s' if rounds > 1 else ''}")
    words, rest = _demo_words(cfg.get("tasks", []), cfg.get("env_options", {}))
    parts += words + [f"{k}={v}" for k, v in sorted(rest.items())]
    defaults = get_policy(cfg["policy"]).config().as_dict()
    changed = {k: v for s in cfg.get("policy_settings", {}).values() for k, v in s.items()
               if k in ("mode", "inputs", "temporal_ensemble") and v != defaults.get(k)}
    parts += [f"{k}={v}" for k, v in sorted(changed.items())]
    for env_id, cams in cfg.get("cameras", {}).items():
        if tuple(cams) != get_spec(env_id).default_cameras:
            parts.append(f"cameras {','.join(cams)}")
            break
    parts.append(f"seeds {','.join(map(str, cfg['train_seeds']))}")
    if cfg.get("eval_every"):
        parts.append(f"eval every {cfg['eval_every']} epochs")
    return "; ".join(parts)


def overall(run: dict[str, Any]) -> tuple[float, float, float] | None:
    """IQM of the run's per-task success rates with a stratified-bootstrap interval (in percent)."""
    groups = [[float(e["success"]) for c in finished_cells(run, t).values() for e in c["episodes"]]
              for t in run["config"]["tasks"]]
    groups = [g for g in groups if g]
    if not groups:
        return None
    point, lo, hi = stratified_bootstrap(groups, iqm if len(groups) > 2 else np.mean)
    return 100 * point, 100 * lo, 100 * hi


def markdown_table(runs: list[dict[str, Any]], marked: AbstractSet[str] = frozenset()) -> str:
    """One Markdown table: a row per run, a column per task, cells as :func:`cell_text`."""
    tasks = list(dict.fromkeys(t for r in runs for t in r["config"]["tasks"]))
    names = [get_spec(t).task for t in tasks]
    header = "| encoder | policy | preset | protocol | " + " | ".join(names) + " | IQM | episodes/task |"
    lines = [header, "|" + "---|" * (6 + len(tasks))]
    periodic = False
    for r in runs:
        cfg = r["config"]
        cells, counts = [], set()
        for t in tasks:
            k, n = task_outcomes(r, t)
            text = cell_text(k, n)
            for label, value in metric_means(r, t).items():
                text += f"; {label} {value:.3f}"
            errors = physics_errors(r, t)
            if errors:
                text += f"; physics errors {errors}/{n}"
            if (best := best_over_training(r, t)) is not None:
                text += f"; best of {best[1]} evaluations {best[0]:.1f}"
                periodic = True
            cells.append(text)
            counts.add(n)
        agg = overall(r)
        agg_text = "–" if agg is None else f"{agg[0]:.1f} [{agg[1]:.1f}, {agg[2]:.1f}]"
        mark = MARK if r["run_id"] in marked else ""
        lines.append(f"| {cfg['encoder']}{mark} | {cfg['policy']} | {cfg['preset']} | {protocol(r)} | "
                     + " | ".join(cells) + f" | {agg_text} | {'/'.join(str(c) for c in sorted(counts))} |")
    if periodic:
        lines += ["", BEST_NOTE]
    return "\n".join(lines)


def paired_episodes(run: dict[str, Any], env_id: str, *,
                    partial: bool = False) -> dict[tuple[int, int], dict[str, Any]]:
    """A run's finished episodes of one task by (training seed, evaluation seed): what pairs with another run
    (``partial``: the episodes of unfinished cells too)."""
    cells = run["results"].get(env_id, {}) if partial else finished_cells(run, env_id)
    return {(int(seed), e["seed"]): e for seed, cell in cells.items() for e in cell["episodes"]}


def paired_comparison(a: dict[str, Any], b: dict[str, Any], *, partial: bool = False) -> dict[str, PairedResult | None]:
    """B - A per shared task and ``"pooled"`` over them, on the episodes both runs ran.

    Success is compared by exact McNemar on the discordant pairs; pooled, every task's pairs count
    together (each discordant pair is a coin flip under the null, whichever task it comes from). A
    suite whose every task declares a metric (PushT's score) is compared on that metric by the paired
    sign-flip test instead, per task and pooled.
    """
    tasks = [t for t in a["config"]["tasks"] if t in b["config"]["tasks"]]
    by_metric = bool(tasks) and all(get_spec(t).metrics for t in tasks)
    out: dict[str, PairedResult | None] = {}
    pooled_a, pooled_b = [], []
    for t in tasks:
        va, vb = paired_values(paired_episodes(a, t, partial=partial), paired_episodes(b, t, partial=partial),
                               metric=get_spec(t).metrics[0].name if by_metric else None)
        if not va:
            out[t] = None
            continue
        out[t] = paired_test(va, vb, by_metric=by_metric)
        pooled_a += va
        pooled_b += vb
    if pooled_a:
        out["pooled"] = paired_test(pooled_a, pooled_b, by_metric=by_metric)
    return out


def paired_text(result: PairedResult | None) -> str:
    """``"+25.0 (p 0.031; 0 vs 3)"``: B - A in points (success) or units (a score), its p and the discordant pairs."""
    if result is None:
        return "–"
    if result.test == "exact McNemar":
        return f"{100 * result.difference:+.1f} (p {result.p_value:.2g}; {result.a_only} vs {result.b_only})"
    return f"{result.difference:+.3f} (p {result.p_value:.2g})"


def mde_text(result: PairedResult | None) -> str:
    """``"±21.9"``: the smallest |B - A| the comparison could have detected (:func:`h2r_eval.stats.detectable`),
    in points (success) or the score's units; ``"> 100"`` when no difference could."""
    if result is None or not result.n:
        return "–"
    mde = detectable(result)
    if result.test == "exact McNemar":
        return "> 100" if mde is None else f"±{100 * mde:.1f}"
    return "–" if mde is None else f"±{mde:.3f}"


MDE_NOTE = (f"MDE: the smallest |B − A| detectable at α {MDE_ALPHA} with power {MDE_POWER} over the episodes run, "
            "at the observed share of discordant pairs (exact McNemar power, `h2r-eval power`); a difference smaller "
            "than it may exist and go unseen")


def comparison_table(runs: list[dict[str, Any]]) -> str:
    """Every pair of runs (earlier row as B, later as A) compared episode by episode: :func:`paired_comparison`.

    Returns ``""`` for fewer than two runs."""
    if len(runs) < 2:
        return ""
    tasks = list(dict.fromkeys(t for r in runs for t in r["config"]["tasks"]))
    lines = ["| B − A | " + " | ".join(get_spec(t).task for t in tasks) + " | pooled |", "|" + "---|" * (len(tasks) + 2)]
    from h2r_eval.tables.fingerprints import numerics_conflicts

    tests, mixed = set(), []
    for i, b in enumerate(runs):
        for a in runs[i + 1:]:
            result = paired_comparison(a, b)
            tests |= {r.test for r in result.values() if r is not None}
            numerics, _ = numerics_conflicts([a, b])
            mixed += numerics
            lines.append(f"| {_row_name(b, runs)} − {_row_name(a, runs)}{f' {MARK}' if numerics else ''} | "
                         + " | ".join(paired_text(result.get(t)) for t in tasks)
                         + f" | {paired_text(result.get('pooled'))} |")
            lines.append(f"| MDE (α {MDE_ALPHA}, power {MDE_POWER}) | "
                         + " | ".join(mde_text(result.get(t)) for t in tasks)
                         + f" | {mde_text(result.get('pooled'))} |")
    how = ("success in points with exact McNemar p and the discordant pairs (only A, only B)"
           if "exact McNemar" in tests else "")
    if "paired sign-flip permutation" in tests:
        how += ("; " if how else "") + "the task's score, paired sign-flip permutation p"
    foot = [f"{MARK} {line}: the pair shares its evaluation seeds, but its policies are two draws of the training "
            "noise, not one (see docs/reproducibility.md)" for line in dict.fromkeys(mixed)]
    return "\n".join([*lines, "", (f"Paired on shared (training seed, evaluation seed) episodes: {how}. "
                      "p < 0.01 pooled is what the validity protocol asks of a benchmark that tells two encoders apart. "
                      f"{MDE_NOTE}."), *foot])


def _row_name(run: dict[str, Any], runs: list[dict[str, Any]]) -> str:
    """The encoder, with the policy and preset where the runs do not share them."""
    name = run["config"]["encoder"]
    for key in ("policy", "preset"):
        if len({r["config"][key] for r in runs}) > 1:
            name += f" {run['config'][key]}"
    return name


def leaderboard_key(run: dict[str, Any]) -> str:
    """Everything a run's configuration says except the encoder's fingerprint (a re-built encoder)."""
    return config_hash({k: v for k, v in run["config"].items() if k != "encoder_fingerprint"})


def sections(results_dir: Path = RESULTS_DIR, *, allow_mismatch: bool = False) -> dict[str, tuple[list, set[str]]]:
    """Per suite, its newest run per configuration and the ids of runs with conflicting fingerprints.

    Raises:
        ConfigError: conflicting fingerprints within a suite, unless ``allow_mismatch``.
    """
    from h2r_eval.tables.fingerprints import fingerprint_conflicts

    latest: dict[str, dict[str, Any]] = {}
    for r in load_runs(results_dir):
        latest[leaderboard_key(r)] = r
    out = {}
    for suite in sorted({r["config"]["suite"] for r in latest.values()}):
        runs = [r for r in latest.values() if r["config"]["suite"] == suite]
        conflicts, marked = fingerprint_conflicts(runs)
        if conflicts and not allow_mismatch:
            raise ConfigError(f"the {suite} leaderboard would mix runs with different fingerprints ({conflicts[0]}); "
                              "rerun them with one stack, or pass --allow-mismatch to show them marked")
        out[suite] = (runs, marked)
    return out


INTRO = [
    "Success rate (%) per task with its Wilson 95% interval, pooled over training seeds, on the",
    "fixed evaluation seeds `100000 + i` (identical for every encoder). Tasks with a declared metric add",
    "its mean over episodes: PushT's score is Diffusion Policy's (the maximum coverage reached), the",
    "number the paper reports for PushT. IQM: the interquartile mean of a row's task success rates",
    "(the mean for fewer than three tasks) with a stratified-bootstrap 95% interval. A row is one",
    "configuration (encoder, policy, preset, protocol). Episodes the simulator ended with an instability",
    "warning count as failures and are shown as `physics errors k/n`. Checkpoint rule: final checkpoint. Generated by",
    "`h2r-eval report` from `results/runs/*.json`.",
]


def leaderboard(results_dir: Path = RESULTS_DIR, *, allow_mismatch: bool = False, found: dict | None = None) -> str:
    """The text of ``LEADERBOARD.md``: one section per suite (``found``: :func:`sections`, if read already)."""
    out = ["# h2r leaderboard", "", *INTRO, ""]
    found = sections(results_dir, allow_mismatch=allow_mismatch) if found is None else found
    for suite, (runs, marked) in found.items():
        out += [f"## {suite}", "", markdown_table(runs, marked), ""]
        if marked:
            out += [f"{MARK} fingerprints differ from another row's (shown with --allow-mismatch).", ""]
    if not found:
        out.append("No runs yet: `h2r-eval --encoder random-vit-tiny --suite cortexbench --policy bc --preset quick`.")
    return "\n".join(out) + "\n"
