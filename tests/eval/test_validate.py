"""The validity protocol: its verdict from known outcomes, and ``h2r-eval validate`` per suite (slow)."""

from __future__ import annotations

import pytest

from h2r_eval.validate import ALPHA, FLOOR, ORACLE, Outcome, assess, validity_markdown

ASSEMBLY, HAMMER, PUSHT = "h2r/CortexBench-Assembly-v0", "h2r/CortexBench-Hammer-v0", "h2r/PushT-PushT-v0"


def _run(encoder: str, outcomes: dict[str, list], metric: str | None = None) -> dict:
    """A result file's essentials: per task one training-seed cell of episodes on seeds 100000 + i."""
    results = {}
    for env_id, values in outcomes.items():
        episodes = [{"seed": 100000 + i, "success": bool(v >= 0.95 if metric else v), "length": 10,
                     "physics_error": False, "subgoals": {}, **({metric: float(v)} if metric else {})}
                    for i, v in enumerate(values)]
        results[env_id] = {"0": {"episodes": episodes, "gradient_steps": 400}}
    tasks = list(outcomes)
    return {"config": {"encoder": encoder, "tasks": tasks, "eval_seeds": {t: [100000 + i for i in range(len(v))]
                                                                          for t, v in outcomes.items()}},
            "results": results, "timings": {"total_s": 120.0}}


def test_verdict_needs_the_ceiling_on_every_task_and_a_pooled_separation():
    n = 25
    oracle = _run(ORACLE, {ASSEMBLY: [1] * 24 + [0], HAMMER: [1] * 14 + [0] * 11})
    floor = _run(FLOOR, {ASSEMBLY: [0] * n, HAMMER: [0] * n})
    experts = {ASSEMBLY: Outcome(25, 25), HAMMER: Outcome(25, 25)}
    v = assess("cortexbench", {ORACLE: oracle, FLOOR: floor}, experts, policy="bc", preset="quick")
    by_task = {t.env_id: t for t in v.tasks}
    assert by_task[ASSEMBLY].ceiling_reached and by_task[ASSEMBLY].ceiling_share() == pytest.approx(0.96)
    assert not by_task[HAMMER].ceiling_reached, "14/25 is 56% of the expert's 100%: under the 60% ceiling"
    pooled = v.pooled[ORACLE]
    assert (pooled.a_only, pooled.b_only) == (0, 38) and pooled.p_value < ALPHA
    assert v.separates and not v.valid
    text = validity_markdown(v, "h2r-eval validate --suite cortexbench")
    assert "| Hammer | 100.0 (25/25) | 56.0 (14/25) | 0.0 (0/25) | 56% |" in text and "**no**" in text
    assert "ceiling not reached on Hammer" in text and "400" in text and "oracle-state 2.0 min" in text
    # 15/25 reaches 60% of the expert: valid
    oracle = _run(ORACLE, {ASSEMBLY: [1] * 24 + [0], HAMMER: [1] * 15 + [0] * 10})
    assert assess("cortexbench", {ORACLE: oracle, FLOOR: floor}, experts, policy="bc", preset="quick").valid
    # a floor as good as the oracle: the suite does not separate them
    v = assess("cortexbench", {ORACLE: oracle, FLOOR: oracle}, experts, policy="bc", preset="quick")
    assert v.pooled[ORACLE].p_value == 1.0 and not v.separates and "not below 0.01" in validity_markdown(v)


def test_a_scored_task_is_judged_by_its_score():
    scores_oracle = [0.7] * 20 + [1.0] * 5
    oracle = _run(ORACLE, {PUSHT: scores_oracle}, metric="max_coverage")
    floor = _run(FLOOR, {PUSHT: [0.2] * 25}, metric="max_coverage")
    v = assess("pusht", {ORACLE: oracle, FLOOR: floor}, {PUSHT: Outcome(25, 25, 0.99)}, policy="dp", preset="quick")
    (task,) = v.tasks
    assert task.encoders[ORACLE].score == pytest.approx(0.76) and task.ceiling_reached
    assert v.pooled[ORACLE].test == "paired sign-flip permutation" and v.pooled[ORACLE].p_value < ALPHA and v.valid
    low = _run(ORACLE, {PUSHT: [0.5] * 25}, metric="max_coverage")
    assert not assess("pusht", {ORACLE: low, FLOOR: floor}, {PUSHT: Outcome(25, 25, 0.99)}, policy="dp",
                      preset="quick").tasks[0].ceiling_reached, "a score of 0.5 is under the 0.6 ceiling"


@pytest.mark.slow
@pytest.mark.parametrize(("suite", "policy", "extra"), [("cortexbench", "bc", []), ("pusht", "dp", []),
                                                        ("robomimic", "bc", ["--tasks", "Lift"]),
                                                        ("rlbench", "bc", ["--tasks", "CloseBox"]),
                                                        ("ur5gripper", "act", ["--tasks", "PickCube"])])
def test_validate_command_smoke_per_suite(tmp_path, capsys, suite, policy, extra):
    from h2r_eval.cli import main

    out = tmp_path / "validity.md"
    assert main(["validate", "--suite", suite, "--policy", policy, "--preset", "smoke", "--encoders",
                 f"{ORACLE},{FLOOR}", "--results", str(tmp_path / "results"), "--out", str(out), "--no-progress",
                 *extra]) == 0
    text = out.read_text()
    assert text in capsys.readouterr().out
    assert f"### {suite} — {policy}, preset smoke, 2 evaluation episodes per task" in text
    assert f"`h2r-eval validate --suite {suite} --policy {policy} --preset smoke" in text
    rows = [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| task")]
    assert rows and all(line.count("(") >= 3 and "/2)" in line for line in rows), rows
    assert "Verdict: **" in text and "Wall time per encoder: oracle-state" in text
    assert len(list((tmp_path / "results" / "runs").glob("*.json"))) == 2


def test_missing_default_weights_are_refused_before_any_run(tmp_path, monkeypatch, capsys):
    from h2r_eval.cli import main

    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    assert main(["validate", "--suite", "cortexbench", "--preset", "smoke", "--results", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "h2r-eval pretrain --preset sim-mae-tiny" in err[0]
    assert "--encoders oracle-state,random-vit-tiny" in err[0] and not (tmp_path / "r").exists()


def test_the_ladder_is_judged_by_its_order_and_its_top_pixel_rung():
    from h2r_eval.probe import ProbeResult
    from h2r_eval.validate import assess_ladder, ladder_encoders, ladder_markdown, rung_label

    rungs = ladder_encoders("cortexbench")
    assert rungs[0] == FLOOR and rungs[-1] == ORACLE and [rung_label(r) for r in rungs[1:4]] == [
        "distilled@0.1", "distilled@0.3", "distilled@1"]
    n = 50
    successes = {FLOOR: (0, 10), rungs[1]: (5, 20), rungs[2]: (12, 30), rungs[3]: (25, 40), ORACLE: (50, 45)}
    # nested successes: each rung succeeds on the episodes the one below did, and more
    runs = {e: _run(e, {ASSEMBLY: [1] * a + [0] * (n - a), HAMMER: [1] * h + [0] * (n - h)})
            for e, (a, h) in successes.items()}
    probe = ProbeResult("cortexbench", "quick", r2={e: {ASSEMBLY: r, HAMMER: r} for e, r in
                                                    zip(rungs, (0.0, 0.3, 0.5, 0.7, 0.99))},
                        seconds={e: 1.0 for e in rungs})
    v = assess_ladder("cortexbench", runs, rungs, policy="bc", preset="quick", probe=probe)
    assert v.tau["pooled"] == pytest.approx(1.0) and v.tau[ASSEMBLY] == pytest.approx(1.0)
    assert v.values["pooled"][rungs[3]] == pytest.approx(65 / 100)
    assert (v.top_vs_floor.a_only, v.top_vs_floor.b_only) == (0, 55) and v.ranks
    assert v.spearman[0] == pytest.approx(1.0)
    assert [r.b_only for r in v.adjacent["pooled"]] == [15, 17, 23, 30]
    text = ladder_markdown(v, "h2r-eval validate --ladder --suite cortexbench")
    assert "**ranks pixel encoders**" in text and "| **pooled** | 10.0 | 25.0 | 42.0 | 65.0 | 95.0 |" in text
    assert "Spearman ρ between probe R² and pooled success over the 5 encoders: 1.00" in text
    # two rungs swapped: tau drops to exactly 0.8 pooled (one inverted pair of ten), which still ranks
    swapped = dict(runs)
    swapped[rungs[1]], swapped[rungs[2]] = runs[rungs[2]], runs[rungs[1]]
    v = assess_ladder("cortexbench", swapped, rungs, policy="bc", preset="quick")
    assert v.tau["pooled"] >= 0.8 and v.tau["pooled"] == pytest.approx(0.8) and v.ranks
    # ... a second inversion (the top pixel rung below the one under it) does not: tau 0.6
    twice = dict(swapped)
    twice[rungs[2]], twice[rungs[3]] = swapped[rungs[3]], swapped[rungs[2]]
    v = assess_ladder("cortexbench", twice, rungs, policy="bc", preset="quick")
    assert v.tau["pooled"] == pytest.approx(0.6) and not v.ranks
    assert "pooled Kendall τ is not ≥ 0.8" in ladder_markdown(v)
    # the top pixel rung no better than random: not ranked
    flat = dict(runs)
    flat[rungs[3]] = runs[FLOOR]
    v = assess_ladder("cortexbench", flat, rungs, policy="bc", preset="quick")
    assert not v.ranks and "does not beat random at pooled p < 0.01" in ladder_markdown(v)
