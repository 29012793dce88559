"""Two runs on one ``$H2R_HOME``: the second waits for the first's demo entry and cell and reuses them.

Deterministic: the test holds the lock itself, waits until the second process says it is waiting,
puts the finished work in place (copied from a run made beforehand), releases the lock and checks
that the waiting process used that work instead of doing it again.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import subprocess
import sys
import time

from h2r_base.storage import file_lock
from h2r_eval.cli import main

ARGS = ["--suite", "pusht", "--preset", "smoke", "--no-progress"]
RUN = ["--encoder", "oracle-state", "--policy", "bc", *ARGS]


def _start(args, home):
    return subprocess.Popen([sys.executable, "-m", "h2r_eval.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "H2R_HOME": str(home)})


def _wait_for(proc, needle, timeout=120.0):
    seen = ""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([proc.stderr], [], [], 1.0)
        if ready:
            line = proc.stderr.readline()
            seen += line
            if needle in line:
                return seen
            if not line and proc.poll() is not None:
                break
    proc.kill()
    raise AssertionError(f"no '{needle}' from the second process; it said: {seen}")


def test_a_second_run_waits_and_reuses_the_demos_and_the_cell(tmp_path, monkeypatch):
    first_home, home = tmp_path / "first", tmp_path / "home"
    monkeypatch.setenv("H2R_HOME", str(first_home))
    assert main([*RUN, "--results", str(tmp_path / "first-results")]) == 0
    [entry] = (first_home / "demos").glob("*/*/")
    [record] = (tmp_path / "first-results" / "runs").glob("*.json")

    # the demo entry: `demos record` waits on the lock, then finds the episodes there
    target = home / "demos" / entry.parent.name / entry.name
    with file_lock(target.with_name(f".{entry.name}.lock"), "test"):
        proc = _start(["demos", "record", *ARGS, "--workers", "1"], home)
        _wait_for(proc, "waiting: another process is recording these demos")
        shutil.copytree(entry, target)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "0 new expert steps" in out, out

    # the cell: `run` waits on the cell's lock, then finds it finished and trains nothing
    results = tmp_path / "results"
    cell_lock = results / "runs" / f".{record.stem}.PushT-seed0.lock"
    with file_lock(cell_lock, "test"):
        proc = _start([*RUN, "--results", str(results)], home)
        _wait_for(proc, "waiting: another run is training this cell")
        shutil.copy(record, results / "runs" / record.name)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    saved = json.loads((results / "runs" / record.name).read_text())
    assert saved["results"] == json.loads(record.read_text())["results"], "the finished cell is kept as it was"
    assert not (home / "policies" / record.stem).exists(), "no policy was trained"


def test_a_save_takes_in_what_another_record_wrote_and_rereads_nothing_alone(tmp_path, monkeypatch):
    from pathlib import Path

    from h2r_eval.results import RunRecord

    config = {"encoder": "e", "suite": "s", "policy": "bc", "preset": "smoke"}
    ours, episode = RunRecord(config, tmp_path), {"seed": 100000, "success": True, "length": 3}
    ours.add_episode("h2r/X-v0", 0, episode)
    theirs = RunRecord(config, tmp_path)  # a second process on the same file
    theirs.add_cell("h2r/X-v0", 1, {"success_rate": 1.0, "episodes": [episode]})
    theirs.save()
    reads = []
    real = Path.read_text
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: (reads.append(self), real(self, *a, **k))[1])
    ours.add_episode("h2r/X-v0", 0, {**episode, "seed": 100001})
    assert reads == [ours.path], "the file another record replaced is read once"
    on_disk = json.loads(real(ours.path))["results"]["h2r/X-v0"]
    assert set(on_disk) == {"0", "1"} and len(on_disk["0"]["episodes"]) == 2, "neither record's cell is lost"
    reads.clear()
    for i in range(2, 6):
        ours.add_episode("h2r/X-v0", 0, {**episode, "seed": 100000 + i})
    assert reads == [], "saves of a file only this record wrote read nothing back"
    assert len(json.loads(real(ours.path))["results"]["h2r/X-v0"]["0"]["episodes"]) == 6
