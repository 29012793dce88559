"""``h2r-eval submit``: a result file made elsewhere is validated against the published schema and checked."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from h2r_eval.pipeline import RunRequest, run
from h2r_eval.presets import PRESETS


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    root = tmp_path_factory.mktemp("elsewhere")
    record = run(RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                            tasks=["Hammer"], results_dir=root, progress=False))
    return record.path


def _submit(path, results):
    return subprocess.run([sys.executable, "-m", "h2r_eval.cli", "submit", str(path), "--results", str(results)],
                          capture_output=True, text=True)


def test_a_valid_file_is_added(result_file, tmp_path):
    out = _submit(result_file, tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads((tmp_path / "runs" / result_file.name).read_text()) == json.loads(result_file.read_text())
    assert _submit(result_file, tmp_path).returncode == 0, "the same file again is fine"


@pytest.mark.parametrize("damage,needle", [
    (lambda d: d["config"].pop("encoder"), "config: 'encoder' is a required property"),
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"]["0"]["episodes"][0].update(success="yes"),
     "results/h2r/CortexBench-Hammer-v0/0/episodes/0/success: 'yes' is not of type 'boolean'"),
    (lambda d: d.update(schema_version=1), "schema_version: 2 was expected"),
    (lambda d: d["fingerprints"]["assets"].update({"h2r/CortexBench-Hammer-v0": "0" * 64}), "other asset files"),
    (lambda d: d["config"]["eval_seeds"].update({"h2r/CortexBench-Hammer-v0": [1, 2]}), "canonical seeds"),
    (lambda d: d.update(run_id="x-0123456789"), "is not the id its config hashes to"),
    # forged: the cell's episodes copied 50 times and all marked successful
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"]["0"].update(
        episodes=[{**e, "success": True} for e in d["results"]["h2r/CortexBench-Hammer-v0"]["0"]["episodes"] * 50]),
     "evaluation episodes repeat a seed"),
    # impossible: what the schema cannot see
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"]["0"]["episodes"][0].update(seed=7),
     "episodes/0/seed: 7 is not one of the task's evaluation seeds"),
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"].update({"5": d["results"]["h2r/CortexBench-Hammer-v0"]["0"]}),
     "results/h2r/CortexBench-Hammer-v0/5: not one of the config's training seeds"),
    (lambda d: d["results"].update({"h2r/CortexBench-Assembly-v0": d["results"]["h2r/CortexBench-Hammer-v0"]}),
     "results/h2r/CortexBench-Assembly-v0: a task the config does not list"),
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"]["0"]["episodes"][0].update(length=10**12),
     "more than the task allows"),
    (lambda d: d["results"]["h2r/CortexBench-Hammer-v0"]["0"].update(success_rate=float("nan")),
     "NaN is not a number JSON allows"),
])
def test_a_bad_file_is_one_line_exit_2_and_nothing_written(result_file, tmp_path, damage, needle):
    data = json.loads(result_file.read_text())
    damage(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    out = _submit(bad, tmp_path / "results")
    assert out.returncode == 2 and needle in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert not (tmp_path / "results").exists()


def test_a_file_over_the_size_cap_is_not_read(tmp_path, monkeypatch, capsys):
    from h2r_eval import submit

    monkeypatch.setattr(submit, "MAX_BYTES", 1000)
    big = tmp_path / "big.json"
    big.write_text(json.dumps({"x": "y" * 2000}))
    with pytest.raises(submit.ConfigError, match="more than a result file can be .0 MiB.; nothing read"):
        submit.submit(big, tmp_path / "results")
    assert not (tmp_path / "results").exists()


def test_not_json(tmp_path):
    (tmp_path / "x.json").write_text("{")
    out = _submit(tmp_path / "x.json", tmp_path / "results")
    assert out.returncode == 2 and "not a readable JSON file" in out.stderr
