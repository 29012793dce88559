"""No orphaned workers: every process a run starts dies with it, whatever ends it, and a rerun resumes.

The processes are found by an environment tag the test sets on the command it starts (children inherit
it): the env workers, the demo-recording workers and multiprocessing's resource tracker all carry it.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
H2R_EVAL = str(Path(sys.executable).with_name("h2r-eval"))
TAG = "H2R_TEST_PROCESS_TAG"


def tagged(tag: str) -> list[int]:
    """The live processes whose environment carries ``TAG=tag`` (zombies excluded)."""
    needle = f"{TAG}={tag}".encode()
    pids = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            state = (proc / "stat").read_text().rsplit(")", 1)[-1].split()[0]
            if needle in (proc / "environ").read_bytes().split(b"\0") and state != "Z":
                pids.append(int(proc.name))
        except OSError:  # gone meanwhile, or not ours to read
            continue
    return pids


def start(args: list[str], tag: str, home: Path) -> subprocess.Popen:
    env = {**os.environ, TAG: tag, "H2R_HOME": str(home), "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    env.pop("H2R_WORKERS", None)
    # the child handles Ctrl-C as a shell's foreground job does whatever this process's SIGINT is now: an
    # ignored SIGINT is inherited (and Python keeps it), a handled one is default after exec
    handler = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True)
    finally:
        signal.signal(signal.SIGINT, handler)


def wait_for(condition, timeout: float, step: float = 0.2) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(step)
    return condition()


def children_of(parent: subprocess.Popen, tag: str) -> list[int]:
    return [p for p in tagged(tag) if p != parent.pid]


pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")

RECORD = [H2R_EVAL, "demos", "record", "--suite", "cortexbench", "--tasks", "ButtonPress", "--preset", "smoke",
          "--n", "12", "--workers", "2", "--no-progress"]


def _index(home: Path) -> dict:
    (index,) = (home / "demos").rglob("index.json")
    return json.loads(index.read_text())


def test_sigkill_during_demo_recording_leaves_no_worker_and_the_rerun_completes(tmp_path):
    tag, home = uuid.uuid4().hex, tmp_path / "home"
    proc = start(RECORD, tag, home)
    try:
        # two recording workers and the resource tracker appear; let them record a little
        started = wait_for(lambda: len(children_of(proc, tag)) >= 2, 120)
        assert started, proc.stderr.read() if proc.poll() is not None else "no workers"
        assert wait_for(lambda: any((home / "demos").rglob("*.npz")), 120)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert wait_for(lambda: not tagged(tag), 10), f"still alive 10 s after SIGKILL: {tagged(tag)}"
    finally:
        for pid in tagged(tag):
            os.kill(pid, signal.SIGKILL)
    again = subprocess.run(RECORD, cwd=ROOT, env={**os.environ, "H2R_HOME": str(home), "MUJOCO_GL": "egl"},
                           capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    index = _index(home)
    assert sorted(map(int, index)) == list(range(12)), "every seed exactly once"
    files = sorted(p.name for p in (home / "demos").rglob("*.npz"))
    assert len(files) == 12, files


STOPPED = {signal.SIGINT: (130, "h2r-eval: interrupted; rerun the same command to resume"),
           signal.SIGTERM: (143, "h2r-eval: terminated (SIGTERM); rerun the same command to resume")}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_or_sigterm_during_recording_stops_the_workers_at_once_with_one_line(tmp_path, sig):
    tag, home = uuid.uuid4().hex, tmp_path / "home"
    proc = start([*RECORD[:10], "40", *RECORD[11:]], tag, home)  # --n 40: far more than it may finish
    try:
        assert wait_for(lambda: any((home / "demos").rglob("*.npz")), 120), "nothing recorded"
        t0 = time.monotonic()
        if sig == signal.SIGINT:
            os.killpg(proc.pid, sig)  # a terminal's Ctrl-C: the whole process group
        else:
            os.kill(proc.pid, sig)  # SIGTERM to the parent alone (a scheduler, `kill`)
        _, err = proc.communicate(timeout=30)
        took = time.monotonic() - t0
        assert wait_for(lambda: not tagged(tag), 10), f"still alive after Ctrl-C: {tagged(tag)}"
    finally:
        for pid in tagged(tag):
            os.kill(pid, signal.SIGKILL)
    rc, line = STOPPED[sig]
    assert proc.returncode == rc and took < 15, (proc.returncode, took)
    assert err.strip().splitlines() == [line], err
    # no seed started after the interrupt: far fewer than 40 files, and each finished file is indexed or adoptable
    assert len(list((home / "demos").rglob("*.npz"))) < 40


_POOL_SCRIPT = """
import sys
from h2r_eval.envpool import WorkerEnvs
pool = WorkerEnvs("h2r/CortexBench-ButtonPress-v0", {"cameras": ("corner2",), "image_size": 32}, 2, 2)
pool.call("reset", [0, 1], [(100000,), (100001,)])
print("ready", flush=True)
sys.stdin.read()
"""


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_the_evaluation_pool_dies_with_its_parent(tmp_path, sig):
    tag = uuid.uuid4().hex
    env = {**os.environ, TAG: tag, "MUJOCO_GL": "egl", "OMP_NUM_THREADS": "1"}
    proc = subprocess.Popen([sys.executable, "-c", _POOL_SCRIPT], cwd=ROOT, env=env, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready", proc.stderr.read()
        assert len(children_of(proc, tag)) >= 2
        os.kill(proc.pid, sig)
        proc.wait(timeout=10)
        assert wait_for(lambda: not tagged(tag), 10), f"still alive 10 s after {sig.name}: {tagged(tag)}"
    finally:
        for pid in tagged(tag):
            os.kill(pid, signal.SIGKILL)
