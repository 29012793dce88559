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
