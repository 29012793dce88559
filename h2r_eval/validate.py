"""The validity protocol (``h2r-eval validate``): can a suite, at a preset, tell encoders apart?

A benchmark is worth its ability to rank encoders. Per suite this runs (or reuses from ``results/``)
the privileged-state ceiling ``oracle-state``, the floor ``random-vit-tiny`` and the embedded default
``sim-mae-tiny`` on every task with one policy and preset, measures the task's expert on the same
evaluation seeds, and per task prints expert, oracle, random and default success, the oracle's share
of the expert, the paired test of oracle and default against random, and a verdict:

* **ceiling** -- ``oracle-state`` reaches :data:`CEILING` of the expert's success (tasks with a
  declared score, PushT: a score of at least :data:`CEILING`): the protocol can teach the task at all;
* **separates** -- pooled over the suite's tasks, ``oracle-state`` beats ``random-vit-tiny`` with a
  paired p below :data:`ALPHA` (exact McNemar on discordant pairs; PushT's score: paired sign-flip).

The suite is valid at that preset when every task reaches the ceiling and the suite separates.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError
from h2r_envs.specs import get_spec
from h2r_eval.presets import Preset
from h2r_eval.results import RESULTS_DIR, finished_cells, task_outcomes
from h2r_eval.stats import MDE_ALPHA, MDE_POWER, PairedResult

ORACLE, FLOOR, DEFAULT = "oracle-state", "random-vit-tiny", "sim-mae-tiny"
#: The encoders of the protocol, in the order of the table's columns.
ENCODERS = (ORACLE, FLOOR, DEFAULT)
#: The oracle's success must reach this share of the expert's (PushT: this score).
CEILING = 0.6
#: Pooled paired p below which the suite separates the oracle from random.
ALPHA = 0.01


@dataclass
class Outcome:
    """One encoder (or the expert) on one task: successes out of episodes, and the task's score."""

    k: int
    n: int
    score: float | None = None

    @property
    def rate(self) -> float:
        return self.k / self.n if self.n else 0.0

    def text(self) -> str:
        if not self.n:
            return "–"
        out = f"{100 * self.rate:.1f} ({self.k}/{self.n})"
        return out + (f" (score {self.score:.3f})" if self.score is not None else "")


@dataclass
class TaskValidity:
    env_id: str
    expert: Outcome
    encoders: dict[str, Outcome]
    versus_floor: dict[str, PairedResult | None]
    """Per encoder but the floor: the paired test of it against ``random-vit-tiny`` on this task."""
    gradient_steps: int | None = None

    @property
    def ceiling_reached(self) -> bool:
        oracle = self.encoders.get(ORACLE)
        if oracle is None or not oracle.n:
            return False
        if oracle.score is not None:
            return oracle.score >= CEILING
        return oracle.rate >= CEILING * self.expert.rate

    def ceiling_share(self) -> float | None:
        """The oracle's success as a share of the expert's (``None`` for a scored task or no expert success)."""
        oracle = self.encoders.get(ORACLE)
        if oracle is None or oracle.score is not None or not self.expert.rate:
            return None
        return oracle.rate / self.expert.rate


@dataclass
class SuiteValidity:
    suite: str
    policy: str
    preset: str
    tasks: list[TaskValidity]
    pooled: dict[str, PairedResult | None]
    """Per encoder but the floor: its paired test against ``random-vit-tiny`` over every task."""
    wall_s: dict[str, float] = field(default_factory=dict)
    """Per encoder: the run's wall time (summed over resumes)."""
    n_eval: int = 0

    @property
    def separates(self) -> bool:
        oracle = self.pooled.get(ORACLE)
        return oracle is not None and oracle.difference > 0 and oracle.p_value < ALPHA

    @property
    def valid(self) -> bool:
        return self.separates and all(t.ceiling_reached for t in self.tasks)


def _outcome(run: dict[str, Any], env_id: str) -> Outcome:
    from h2r_eval.report import metric_means

    k, n = task_outcomes(run, env_id)
    return Outcome(k, n, next(iter(metric_means(run, env_id).values()), None))


def expert_outcome(env_id: str, seeds: list[int], *, env_options: dict | None = None,
                   max_episode_steps: int | None = None, progress: bool = True) -> Outcome:
    """The task's expert on the evaluation seeds and episode limit (state observations, no rendering)."""
    from h2r_eval.expert_stats import measure_expert

    stats = measure_expert(env_id, len(seeds), seeds=seeds, progress=progress, env_options=env_options,
                           max_episode_steps=max_episode_steps)
    return Outcome(stats["successes"], stats["episodes"], stats.get("score"))


def assess(suite: str, runs: dict[str, dict[str, Any]], experts: dict[str, Outcome], *, policy: str,
           preset: str) -> SuiteValidity:
    """The validity of a suite from its runs (one per encoder of :data:`ENCODERS`) and expert outcomes."""
    from h2r_eval.report import paired_comparison

    floor = runs.get(FLOOR)
    versus = {e: paired_comparison(floor, r) for e, r in runs.items() if e != FLOOR and floor is not None}
    tasks = []
    env_ids = list(next(iter(runs.values()))["config"]["tasks"])
    for env_id in env_ids:
        oracle_cells = finished_cells(runs[ORACLE], env_id) if ORACLE in runs else {}
        steps = [c.get("gradient_steps") for c in oracle_cells.values()]
        tasks.append(TaskValidity(env_id, experts[env_id], {e: _outcome(r, env_id) for e, r in runs.items()},
                                  {e: v.get(env_id) for e, v in versus.items()},
                                  steps[0] if steps and steps[0] is not None else None))
    walls = {e: float(r.get("timings", {}).get("total_s", 0.0)) for e, r in runs.items()}
    n_eval = max((len(t) for r in runs.values() for t in r["config"]["eval_seeds"].values()), default=0)
    return SuiteValidity(suite, policy, preset, tasks, {e: v.get("pooled") for e, v in versus.items()}, walls, n_eval)


def mde_text(result: PairedResult | None) -> str:
    from h2r_eval.report import mde_text as text

    return text(result)


def _p(result: PairedResult | None) -> str:
    if result is None:
        return "–"
    return f"{'+' if result.difference >= 0 else '−'}{result.p_value:.2g}"


def validity_markdown(v: SuiteValidity, command: str | None = None) -> str:
    """The per-task table, the pooled tests, the wall times and the verdict, as Markdown."""
    encoders = [e for e in ENCODERS if any(e in t.encoders for t in v.tasks)]
    others = [e for e in encoders if e != FLOOR]
    head = ["task", "expert", *encoders, "oracle / expert", *[f"p {e} vs random" for e in others],
            "grad steps", "ceiling"]
    lines = [f"### {v.suite} — {v.policy}, preset {v.preset}, {v.n_eval} evaluation episodes per task", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for t in v.tasks:
        share = t.ceiling_share()
        cells = [get_spec(t.env_id).task, t.expert.text(), *[t.encoders[e].text() if e in t.encoders else "–"
                                                             for e in encoders],
                 "–" if share is None else f"{100 * share:.0f}%", *[_p(t.versus_floor.get(e)) for e in others],
                 "–" if t.gradient_steps is None else str(t.gradient_steps), "yes" if t.ceiling_reached else "**no**"]
        lines.append("| " + " | ".join(cells) + " |")
    pooled = "; ".join(f"{e} vs random {_p(v.pooled.get(e))}" for e in others)
    mdes = "; ".join(f"{e} vs random pooled {mde_text(v.pooled.get(e))} ("
                     + ", ".join(f"{get_spec(t.env_id).task} {mde_text(t.versus_floor.get(e))}" for t in v.tasks) + ")"
                     for e in others)
    walls = ", ".join(f"{e} {v.wall_s[e] / 60:.1f} min" for e in encoders if e in v.wall_s)
    verdict = ("**valid**: every task reaches the ceiling and the suite separates the oracle from random"
               if v.valid else "**not valid**: " + "; ".join(
                   ([f"ceiling not reached on {', '.join(get_spec(t.env_id).task for t in v.tasks if not t.ceiling_reached)}"]
                    if not all(t.ceiling_reached for t in v.tasks) else [])
                   + ([f"oracle vs random pooled p is not below {ALPHA}"] if not v.separates else [])))
    lines += ["", f"Pooled paired p (sign: direction of the difference): {pooled}. Wall time per encoder: {walls}.",
              (f"Minimum detectable difference (α {MDE_ALPHA}, power {MDE_POWER}, at each comparison's observed "
              f"discordance, points): {mdes}."),
              f"Verdict: {verdict}.", ""]
    return "\n".join(lines)


def check_weights(names) -> None:
    """Refuse, before any run starts, an encoder of the protocol whose weights are not here."""
    import encoders as zoo

    entries = {e.name: e for e in zoo.available()}
    for name in names:
        e = entries.get(name)
        if e is not None and e.weights_path and not e.weights_available:
            hint = " (build it: h2r-eval pretrain --preset sim-mae-tiny)" if name == DEFAULT else ""
            raise ConfigError(f"{name}'s weights are not at {e.weights_path}{hint}; or leave it out with "
                              f"--encoders {','.join(n for n in names if n != name)}")


def _run_each(encoders: list[str], label: str, *, suite: str, policy: str, preset: Preset, tasks, env_options,
              policy_options, results_dir, progress: bool, workers, log=print) -> dict[str, dict[str, Any]]:
    """One run per encoder with the same settings, every name and weight file checked before any work;
    their result data by encoder."""
    from h2r_eval.pipeline import RunRequest, run

    requests = [RunRequest(encoder=e, suite=suite, policy=policy, preset=preset, tasks=tasks,
                           env_options=dict(env_options or {}), policy_options=dict(policy_options or {}),
                           results_dir=results_dir, progress=progress, workers=workers) for e in encoders]
    check_weights(encoders)
    for r in requests:
        r.validate()
    runs = {}
    for r in requests:
        log(f"{label} {r.encoder_name} on {suite} with {policy}, preset {preset.name}")
        runs[r.encoder_name] = run(r).data
    return runs


def validate(suite: str, *, preset: Preset, policy: str = "bc", tasks: list[str] | None = None,
             encoders: tuple[str, ...] = ENCODERS, results_dir: Path = RESULTS_DIR, policy_options=None,
             env_options: dict | None = None, progress: bool = True, workers: int = 1, log=print) -> SuiteValidity:
    """Run (or resume) the protocol's runs on one suite and assess them (see the module docstring)."""
    runs = _run_each(list(encoders), "[h2r-eval validate]", suite=suite, policy=policy, preset=preset, tasks=tasks,
                     env_options=env_options, policy_options=policy_options, results_dir=results_dir,
                     progress=progress, workers=workers, log=log)
    any_run = next(iter(runs.values()))
    settings = any_run["config"]["preset_settings"]
    experts = {env_id: expert_outcome(env_id, any_run["config"]["eval_seeds"][env_id], env_options=env_options,
                                      max_episode_steps=settings[env_id]["max_episode_steps"], progress=progress)
               for env_id in any_run["config"]["tasks"]}
    return assess(suite, runs, experts, policy=policy, preset=preset.name)


# --- the positive-control ladder (``h2r-eval validate --ladder``) --------------------------------
#: Kendall's tau (pooled) the ladder needs, and the pooled p of distilled@1 against random.
LADDER_TAU = 0.8
LADDER_ALPHA = 0.01


def ladder_encoders(suite: str, env_options: dict | None = None) -> list[str]:
    """The rungs in their known order: random-vit-tiny, distilled-vit-tiny at each ladder fraction, oracle-state."""
    from h2r_eval.distill import LADDER_FRACTIONS, encoder_name

    return [FLOOR, *[encoder_name(suite, f, env_options) for f in LADDER_FRACTIONS], ORACLE]


def rung_label(name: str) -> str:
    """``distilled@0.3`` for a distilled encoder, the name otherwise."""
    from h2r_eval.distill import NAME

    if name.startswith(NAME + "-") and "-f" in name:
        return "distilled@" + name.rsplit("-f", 1)[1]
    return name


@dataclass
class LadderResult:
    suite: str
    policy: str
    preset: str
    rungs: list[str]
    """The ladder's encoders in their known order (worst first)."""
    extra: list[str]
    """Encoders run beside the ladder (not ranked by it; in the probe's correlation)."""
    values: dict[str, dict[str, float]]
    """Per task and ``"pooled"``: per encoder its success rate (a scored task: its score)."""
    outcomes: dict[str, dict[str, Outcome]]
    adjacent: dict[str, list[PairedResult | None]]
    """Per task and ``"pooled"``: the paired test of each rung against the one below it."""
    tau: dict[str, float]
    """Per task and ``"pooled"``: Kendall's tau-b between the known order and the measured values."""
    top_vs_floor: PairedResult | None
    """distilled@1 against random-vit-tiny, pooled."""
    probe_r2: dict[str, float] = field(default_factory=dict)
    """Per encoder, the probe's mean R² over the suite's tasks."""
    spearman: tuple[float, float] | None = None
    """Spearman's rho (and its p) between probe R² and pooled rollout success over every encoder run."""
    wall_s: dict[str, float] = field(default_factory=dict)
    n_eval: int = 0
    probe_seconds: dict[str, float] = field(default_factory=dict)
    sequential: list[tuple[int, int, Any]] = field(default_factory=list)
    """Per adjacent pair of rungs: ``(episodes per cell at the stop, of, decision)`` of ``--until-decided``
    replayed on the episodes run (:func:`h2r_eval.sequential.replay`)."""

    @property
    def ranks(self) -> bool:
        top = self.top_vs_floor
        return (self.tau.get("pooled", float("nan")) >= LADDER_TAU and top is not None and top.difference > 0
                and top.p_value < LADDER_ALPHA)


def _replay(lo: dict[str, Any], hi: dict[str, Any], env_ids: list[str]) -> tuple[int, int, Any]:
    """``--until-decided`` replayed on two runs' shared episodes: cells interleaved, each in seed order."""
    from h2r_eval.report import paired_episodes
    from h2r_eval.sequential import replay

    cells = []
    for t in env_ids:
        a, b = paired_episodes(lo, t), paired_episodes(hi, t)
        for train_seed in sorted({k[0] for k in a} & {k[0] for k in b}):
            keys = sorted(k for k in set(a) & set(b) if k[0] == train_seed)
            cells.append([(bool(a[k]["success"]), bool(b[k]["success"])) for k in keys])
    n = min((len(c) for c in cells), default=0)
    pairs = [c[i] for i in range(n) for c in cells]
    k, decision = replay(pairs, cells=max(1, len(cells)))
    return k, n, decision


def _kendall(values: list[float]) -> float:
    from scipy.stats import kendalltau

    if len(set(values)) < 2:
        return float("nan")
    # tau-b is a ratio of pair counts; scipy's float arithmetic gives 0.7999999999999999 for one
    # inverted pair of five rungs, which must meet a threshold of 0.8
    return round(float(kendalltau(list(range(len(values))), values).statistic), 12)


def assess_ladder(suite: str, runs: dict[str, dict[str, Any]], rungs: list[str], *, policy: str, preset: str,
                  probe=None) -> LadderResult:
    """The ladder's table from its runs (every rung, plus any extra encoders) and an optional probe result."""
    from scipy.stats import spearmanr

    from h2r_eval.report import paired_comparison

    extra = [e for e in runs if e not in rungs]
    env_ids = list(runs[rungs[0]]["config"]["tasks"])
    outcomes = {t: {e: _outcome(r, t) for e, r in runs.items()} for t in env_ids}
    values: dict[str, dict[str, float]] = {}
    for t in env_ids:
        values[t] = {e: (o.score if o.score is not None else o.rate) for e, o in outcomes[t].items()}
    pooled = {}
    for e in runs:
        scores = [outcomes[t][e].score for t in env_ids]
        if all(s is not None for s in scores):
            pooled[e] = sum(s for s in scores if s is not None) / len(env_ids)
        else:
            k, n = sum(outcomes[t][e].k for t in env_ids), sum(outcomes[t][e].n for t in env_ids)
            pooled[e] = k / n if n else 0.0
    values["pooled"] = pooled
    pairs = [paired_comparison(runs[lo], runs[hi]) for lo, hi in itertools.pairwise(rungs)]
    adjacent = {t: [p.get(t) for p in pairs] for t in [*env_ids, "pooled"]}
    tau = {t: _kendall([values[t][e] for e in rungs]) for t in [*env_ids, "pooled"]}
    top = paired_comparison(runs[rungs[0]], runs[rungs[-2]]).get("pooled")
    out = LadderResult(suite, policy, preset, list(rungs), extra, values, outcomes, adjacent, tau, top,
                       wall_s={e: float(r.get("timings", {}).get("total_s", 0.0)) for e, r in runs.items()},
                       n_eval=max((len(s) for r in runs.values() for s in r["config"]["eval_seeds"].values()),
                                  default=0))
    out.sequential = [_replay(runs[lo], runs[hi], env_ids) for lo, hi in itertools.pairwise(rungs)]
    if probe is not None:
        out.probe_r2 = {e: probe.mean(e) for e in probe.r2}
        out.probe_seconds = dict(probe.seconds)
        shared = [e for e in runs if e in out.probe_r2]
        if len(shared) >= 3:
            rho = spearmanr([out.probe_r2[e] for e in shared], [pooled[e] for e in shared])
            out.spearman = (float(rho.statistic), float(rho.pvalue))
    return out


def ladder_markdown(v: LadderResult, command: str | None = None) -> str:
    """The ladder's table: per task and pooled, each rung's success, adjacent paired p, Kendall's tau."""
    encoders = v.rungs + v.extra
    labels = [rung_label(e) for e in encoders]
    pair_heads = [f"p {rung_label(hi)} vs {rung_label(lo)}" for lo, hi in zip(v.rungs, v.rungs[1:])]
    head = ["task", *labels, *pair_heads, "Kendall τ"]
    lines = [f"### Ladder: {v.suite} — {v.policy}, preset {v.preset}, {v.n_eval} evaluation episodes per task", ""]
    if command:
        lines += [f"`{command}`", ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for t in [*v.outcomes, "pooled"]:
        if t == "pooled":
            cells = ["**pooled**", *[f"{100 * v.values[t][e]:.1f}" for e in encoders]]
        else:
            cells = [get_spec(t).task, *[v.outcomes[t][e].text() for e in encoders]]
        cells += [_p(r) for r in v.adjacent[t]]
        cells.append("–" if v.tau[t] != v.tau[t] else f"{v.tau[t]:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    top = v.top_vs_floor
    lines += ["", f"Known order: {' < '.join(rung_label(e) for e in v.rungs)}. Paired p: exact McNemar "
              "(scores: sign-flip) of each rung against the one below it; the sign is the direction of the difference. "
              f"{rung_label(v.rungs[-2])} vs {rung_label(v.rungs[0])} pooled: "
              + ("–" if top is None else
                 f"{100 * top.difference:+.1f} points (p {top.p_value:.2g}), MDE {mde_text(top)}")
              + "."]
    if v.probe_r2:
        probe = ", ".join(f"{rung_label(e)} {v.probe_r2[e]:.3f}" for e in encoders if e in v.probe_r2)
        secs = ", ".join(f"{rung_label(e)} {v.probe_seconds[e]:.1f} s" for e in encoders if e in v.probe_seconds)
        rho = "–" if v.spearman is None else f"{v.spearman[0]:.2f} (p {v.spearman[1]:.2g})"
        lines.append(f"Probe R² (ridge to the task-frame state, held-out demo seeds, mean over tasks): {probe}. "
                     f"Spearman ρ between probe R² and pooled success over the {len(v.probe_r2)} encoders: {rho}. "
                     f"Probe time per encoder: {secs}.")
    walls = ", ".join(f"{rung_label(e)} {v.wall_s[e] / 60:.1f} min" for e in encoders if e in v.wall_s)
    lines.append(f"Wall time per encoder: {walls}.")
    if v.sequential:
        from h2r_eval.sequential import ALPHA, BLOCK

        stops = "; ".join(f"{rung_label(hi)} vs {rung_label(lo)} after {k} of {n} "
                          f"({'decided' if d.decided else 'not decided'})"
                          for (lo, hi), (k, n, d) in zip(zip(v.rungs, v.rungs[1:]), v.sequential))
        run_eps = sum(n for _, n, _ in v.sequential)
        saved = sum(n - k for k, n, _ in v.sequential)
        lines.append(f"`--until-decided` (mixture SPRT at α {ALPHA:g}, a look every {BLOCK} episodes per cell), "
                     f"replayed on these episodes in seed order, would have stopped each adjacent comparison at: "
                     f"{stops} episodes per cell; {saved} of {run_eps} episodes per cell and run saved "
                     f"({100 * saved / max(1, run_eps):.0f}%).")
    reasons = []
    if not v.tau.get("pooled", float("nan")) >= LADDER_TAU:
        reasons.append(f"pooled Kendall τ is not ≥ {LADDER_TAU}")
    if not (top is not None and top.difference > 0 and top.p_value < LADDER_ALPHA):
        reasons.append(f"{rung_label(v.rungs[-2])} does not beat random at pooled p < {LADDER_ALPHA}")
    if v.ranks and top is not None:
        verdict = (f"**ranks pixel encoders**: pooled Kendall τ {v.tau['pooled']:.2f} ≥ {LADDER_TAU} against the known "
                   f"order and {rung_label(v.rungs[-2])} beats random at pooled p {top.p_value:.2g} < {LADDER_ALPHA}")
    else:
        verdict = "**does not rank pixel encoders yet**: " + "; ".join(reasons)
    lines += [f"Verdict: {verdict}.", ""]
    return "\n".join(lines)


def ladder(suite: str, *, preset: Preset, policy: str = "bc", tasks: list[str] | None = None,
           extra: tuple[str, ...] | None = None, results_dir: Path = RESULTS_DIR, policy_options=None,
           env_options: dict | None = None, progress: bool = True, workers: int = 1, log=print) -> LadderResult:
    """Build the distilled rungs (if not built), run (or resume) every rung and ``extra`` with one policy
    and preset, probe every encoder's cached demo features, and assess the ladder.

    ``extra`` defaults to ``sim-mae-tiny`` when its weights are here.
    """
    import encoders as zoo
    from h2r_eval.distill import LADDER_FRACTIONS, distill
    from h2r_eval.probe import probe

    env_options = dict(env_options or {})
    if extra is None:
        entries = {e.name: e for e in zoo.available()}
        extra = (DEFAULT,) if entries[DEFAULT].weights_available else ()
    rungs = ladder_encoders(suite, env_options)
    for f in LADDER_FRACTIONS:
        distill(suite, f, env_options=env_options, progress=progress, workers=workers)
    names = [*rungs, *[e for e in extra if e not in rungs]]
    runs = _run_each(names, "[h2r-eval validate --ladder]", suite=suite, policy=policy, preset=preset, tasks=tasks,
                     env_options=env_options, policy_options=policy_options, results_dir=results_dir,
                     progress=progress, workers=workers, log=log)
    result = probe(names, suite, preset=preset, tasks=tasks, env_options=env_options, progress=progress)
    return assess_ladder(suite, runs, rungs, policy=policy, preset=preset.name, probe=result)
