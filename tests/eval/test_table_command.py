"""``h2r-eval table``: the paper's layout with ours beside it, paired deltas, every output format, tables
whose envs do not exist yet, stand-ins, refused fingerprint mixes, and episode-level resume."""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from h2r_base.errors import ConfigError
from h2r_eval.cli import main
from h2r_eval.tables import get_table_spec, table_specs
from h2r_eval.tables.build import build_table
from h2r_eval.tables.render import render
from tests.conftest import cli_in_process

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def il_res(tmp_path_factory):
    """il_res at the smoke preset, its CortexBench columns only, two different stand-ins (real deltas)."""
    results = tmp_path_factory.mktemp("results")
    build = build_table(get_table_spec("il_res"), preset="smoke", rows=["MAE (SSv2)", "MAE (H2R)"],
                        stand_ins={"MAE (SSv2)": "random-vit-tiny", "MAE (H2R)": "oracle-state"},
                        results_dir=results, progress=False, groups=["CortexBench"])
    return build, results


def test_il_res_layout_with_the_papers_numbers_and_paired_deltas(il_res):
    build, _ = il_res
    text = render(build, "text")
    assert "MAE (SSv2) [stand-in: random-vit-tiny]" in text and "MAE (H2R) [stand-in: oracle-state]" in text
    assert "(84.0)" in text and "(88.0)" in text, "the paper's CortexBench numbers beside ours"
    assert "CloseBox" in text.splitlines()[0], "every paper column is shown"
    lines = text.splitlines()
    at = next(i for i, line in enumerate(lines) if line.startswith("Δ MAE (H2R) − MAE (SSv2)"))
    assert "p=" in lines[at]
    # under the delta: its minimum detectable difference, and the episodes that would see the paper's own
    assert lines[at + 1].startswith("  MDE") and lines[at + 2].startswith("  episodes for the paper's Δ")
    assert "(paper +4.0)" in lines[at + 2] and "MDE: the smallest |B - A|" in text
    rows = {r.label: r for r in build.rows}
    cell = build.cell(rows["MAE (H2R)"], next(c for c in build.columns if c.task == "ButtonPress"))
    assert len(cell.episodes) == 2 and {e["seed"] for e in cell.episodes} == {100000, 100001}
    # only CortexBench ran: the other groups' cells are kept, "not run"
    pusht = build.cell(rows["MAE (H2R)"], next(c for c in build.columns if c.task == "PushT"))
    assert pusht.episodes == [] and pusht.status == "not run"
    box = build.cell(rows["MAE (H2R)"], next(c for c in build.columns if c.task == "CloseBox"))
    assert box.episodes == [] and box.status == "not run", "a registered env outside --groups is not run"
    assert "checkpoint rule: final checkpoint" in text and "exact McNemar" in text


def test_every_format(il_res):
    build, _ = il_res
    latex = render(build, "latex")
    assert r"\toprule" in latex and r"\midrule" in latex and r"\bottomrule" in latex
    assert r"\multicolumn{3}{c}{CortexBench}" in latex and "stand-in: oracle-state" in latex
    records = list(csv.DictReader(io.StringIO(render(build, "csv"))))
    assert {r["kind"] for r in records} == {"row", "delta"}
    hammer = next(r for r in records if r["row"] == "MAE (H2R)" and r["task"] == "Hammer")
    assert hammer["paper"] == "100.0" and hammer["stand_in"] == "oracle-state" and hammer["n"] == "2"
    data = json.loads(render(build, "json"))
    assert data["table"] == "il_res" and any(c["kind"] == "delta" and c["p_value"] is not None for c in data["cells"])
    assert "| MAE (SSv2) [stand-in: random-vit-tiny] |" in render(build, "markdown")


def test_no_run_shows_what_results_hold_and_refuses_mixed_fingerprints(il_res, tmp_path):
    build, results = il_res
    again = build_table(get_table_spec("il_res"), preset="smoke", rows=["MAE (SSv2)", "MAE (H2R)"],
                        groups=["CortexBench"],
                        stand_ins={"MAE (SSv2)": "random-vit-tiny", "MAE (H2R)": "oracle-state"},
                        results_dir=results, run_missing=False, progress=False)
    assert render(again, "json") == render(build, "json")
    mixed = tmp_path / "mixed"
    (mixed / "runs").mkdir(parents=True)
    for i, p in enumerate(sorted((results / "runs").glob("*.json"))):
        data = json.loads(p.read_text())
        if i == 0:
            data["fingerprints"]["assets"] = {k: "0" * 64 for k in data["fingerprints"]["assets"]}
        (mixed / "runs" / p.name).write_text(json.dumps(data))
    kwargs = {"preset": "smoke", "rows": ["MAE (SSv2)", "MAE (H2R)"], "groups": ["CortexBench"], "run_missing": False,
              "progress": False,
              "stand_ins": {"MAE (SSv2)": "random-vit-tiny", "MAE (H2R)": "oracle-state"}, "results_dir": mixed}
    with pytest.raises(ConfigError, match="asset hash of h2r/CortexBench-.* differs"):
        build_table(get_table_spec("il_res"), **kwargs)
    marked = build_table(get_table_spec("il_res"), allow_mismatch=True, **kwargs)
    assert any(c.marked for c in marked.cells.values()) and "‡" in render(marked, "text")


def test_cells_from_another_cpu_class_are_marked_not_refused(il_res, tmp_path):
    _, results = il_res
    other = tmp_path / "other-cpu"
    (other / "runs").mkdir(parents=True)
    for i, p in enumerate(sorted((results / "runs").glob("*.json"))):
        data = json.loads(p.read_text())
        if i == 0:
            for cells in data["results"].values():
                for cell in cells.values():
                    cell["machine"].update(cpu_model="Intel(R) Xeon(R)", cpu_id="family 6 model 106 AVX512",
                                           torch_cpu_capability="AVX512")
        (other / "runs" / p.name).write_text(json.dumps(data))
    build = build_table(get_table_spec("il_res"), preset="smoke", rows=["MAE (SSv2)", "MAE (H2R)"],
                        groups=["CortexBench"], stand_ins={"MAE (SSv2)": "random-vit-tiny", "MAE (H2R)": "oracle-state"},
                        results_dir=other, run_missing=False, progress=False)
    text = render(build, "text")
    assert any(c.marked for c in build.cells.values()) and build.conflicts == []
    assert "‡ cells from different CPU classes or numerics (" in text and "Intel(R) Xeon(R) (family 6 model 106 AVX512) AVX512" in text


@pytest.mark.parametrize("table", ["sub_goal", "real_world", "uva_backbone", "ablation"])
def test_tables_print_the_paper_beside_what_results_hold(table, tmp_path, capsys):
    assert main(["table", table, "--preset", "smoke", "--stand-in", "random-vit-tiny", "--results", str(tmp_path),
                 "--no-run", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert get_table_spec(table).caption.split(" (")[0][:30] in out
    if table == "sub_goal":
        assert "Pick up the cube" in out and "(9/20)" in out and "(13/20)" in out
    elif table == "uva_backbone":
        assert "unsupported here: the UVA policy" in out and "(0.20)" in out
    if table == "real_world":  # the dual-arm Franka replicas are its last three columns, beside the paper's
        assert "PlaceToy" in out and "WeighSauce" in out and "not run (10.0)" in out
    assert "needs" not in out, "every env of the table is registered"
    assert (tmp_path / "tables" / f"{table}.json").is_file(), "kept for the HTML leaderboard"


def test_list_and_bad_input(capsys):
    assert main(["table", "--list"]) == 0
    out = capsys.readouterr().out
    assert all(f"{t}:" in out for t in table_specs()) and "missing: put the weights of mae-h2r at" in out
    for args, needle in ([["table", "il_rez"], "did you mean 'il_res'"],
                         [["table", "il_res", "--rows", "MAE (SSv3)"], "did you mean 'MAE (SSv2)'"],
                         [["table", "il_res", "--stand-in", "random-vit-tny"], "did you mean 'random-vit-tiny'"],
                         [["table", "il_res", "--format", "pdf"], "unknown format 'pdf'"],
                         [["table", "il_res", "--select", "best"], "unknown select 'best'"]):
        rc, out = cli_in_process(args, capsys)  # in-process; the last one again as a real process below
        assert rc == 2 and needle in out.err and len(out.err.strip().splitlines()) == 1, out.err
    out = subprocess.run([sys.executable, "-m", "h2r_eval.cli", *args], capture_output=True, text=True)
    assert out.returncode == 2 and needle in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr


KILLABLE = """
import sys
from dataclasses import replace
from pathlib import Path
from h2r_eval.pipeline import RunRequest, run
from h2r_eval.presets import PRESETS
preset = replace(PRESETS["smoke"], n_eval_episodes=5, n_envs=1, max_episode_steps=40)
run(RunRequest(encoder="random-vit-tiny", suite="cortexbench", policy="bc", preset=preset, tasks=["ButtonPress"],
               end_on_success=False, results_dir=Path(sys.argv[1]), progress=False))
"""


def _partial_episodes(results: Path) -> int:
    for p in (results / "runs").glob("*.json"):
        try:
            cell = json.loads(p.read_text())["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
            return len(cell["episodes"]) if cell.get("partial") else 0
        except (KeyError, ValueError):
            return 0
    return 0


@pytest.mark.parametrize("kills", [("after 1 episode",),
                                   pytest.param(("recording demos", "after 1 episode", "after 3 episodes (resumed)"),
                                                marks=pytest.mark.slow)], ids=["once", "three-times"])
def test_a_run_killed_at_several_points_ends_with_every_episode_exactly_once(kills, tmp_path):
    """SIGKILL after one evaluation episode (``slow``: while recording demos, after one evaluation
    episode, then, resumed, after three): the finished run has each of the 5 episodes once, the same as
    a run never killed."""
    script = tmp_path / "cell.py"
    script.write_text(textwrap.dedent(KILLABLE))
    home = tmp_path / "home"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "H2R_HOME": str(home)}
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    kill_points = [
        ("recording demos", lambda: any((home / "demos").rglob("episode_*.npz"))),
        ("after 1 episode", lambda: 1 <= _partial_episodes(killed) < 5),
        ("after 3 episodes (resumed)", lambda: 3 <= _partial_episodes(killed) < 5),
    ]
    for name, reached in [point for point in kill_points if point[0] in kills]:
        proc = subprocess.Popen([sys.executable, str(script), str(killed)], env=env, cwd=ROOT)
        deadline = time.time() + 300
        while time.time() < deadline and proc.poll() is None and not reached():
            time.sleep(0.01)
        hit = proc.poll() is None and reached()
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert hit and proc.returncode == -signal.SIGKILL, f"kill point '{name}' not reached"
    subprocess.run([sys.executable, str(script), str(killed)], env=env, cwd=ROOT, check=True)
    subprocess.run([sys.executable, str(script), str(reference)], env={**env, "H2R_HOME": str(tmp_path / "ref")},
                   cwd=ROOT, check=True)
    (resumed,) = [json.loads(p.read_text()) for p in (killed / "runs").glob("*.json")]
    (straight,) = [json.loads(p.read_text()) for p in (reference / "runs").glob("*.json")]
    cell = resumed["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert "partial" not in cell and [e["seed"] for e in cell["episodes"]] == [100000 + i for i in range(5)]
    assert resumed["counters"]["eval_episodes"] == 5, "no finished episode run twice, none lost"
    assert cell["episodes"] == straight["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]["episodes"]
    assert resumed["fingerprints"]["demos"] == straight["fingerprints"]["demos"], "the demos recorded across a kill"


@pytest.mark.slow
@pytest.mark.parametrize("table", sorted(table_specs()))
def test_every_table_runs_with_a_stand_in(table, tmp_path_factory, capsys):
    results = tmp_path_factory.getbasetemp() / "every-table-results"  # shared: one stand-in run per group
    assert main(["table", table, "--preset", "smoke", "--stand-in", "random-vit-tiny", "--results", str(results),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    # a table none of whose cells can run here (UVA) prints the paper's numbers and why, with no stand-in
    assert table in out and ("stand-in" in out or "unsupported here" in out)


def test_select_max_uses_the_checkpoints_evaluated_during_training(tmp_path):
    from h2r_eval.pipeline import RunRequest, run
    from h2r_eval.presets import PRESETS
    from h2r_eval.tables.build import collect_cell

    record = run(RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                            tasks=["ButtonPress"], eval_every=1, results_dir=tmp_path, progress=False))
    cell = record.data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert [c["epoch"] for c in cell["checkpoints"]] == [1] and len(cell["checkpoints"][0]["episodes"]) == 2
    assert record.data["config"]["eval_every"] == 1
    final = collect_cell(record.data, "h2r/CortexBench-ButtonPress-v0", "final")
    best = collect_cell(record.data, "h2r/CortexBench-ButtonPress-v0", "max")
    assert final.checkpoints == {"0": -1} and best.checkpoints["0"] in (-1, 1)
    rate = lambda c: sum(e["success"] for e in c.episodes)
    assert rate(best) >= rate(final)
