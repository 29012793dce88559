"""BC on the oracle state learns a CortexBench task: the pipeline carries a real learning signal."""

from __future__ import annotations

from h2r_eval.pipeline import RunRequest, run
from h2r_eval.presets import PRESETS


def test_oracle_bc_solves_button_press(tmp_path):
    request = RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["quick"],
                         tasks=["ButtonPress"], results_dir=tmp_path, progress=False)
    record = run(request)
    cell = record.data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    # CortexBench's quick: 50 rollouts of at most 200 steps, BC for 400 epochs (docs/VALIDITY.md)
    assert cell["demos_used"] == 15 and len(cell["episodes"]) == 50
    assert all(e["length"] <= 200 for e in cell["episodes"])
    assert cell["success_rate"] >= 0.9, cell["success_rate"]
    assert cell["gradient_steps"] % 400 == 0 and 400 <= cell["gradient_steps"] <= 400 * 8
    assert all(e["first_success_step"] == e["length"] for e in cell["episodes"] if e["success"])


def test_no_end_on_success_runs_to_the_limit(tmp_path):
    request = RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                         tasks=["Hammer"], end_on_success=False, results_dir=tmp_path, progress=False)
    episodes = run(request).data["results"]["h2r/CortexBench-Hammer-v0"]["0"]["episodes"]
    assert [e["length"] for e in episodes] == [15, 15]
