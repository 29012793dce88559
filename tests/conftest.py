"""Test-wide settings: a private $H2R_HOME, EGL rendering and capped threads."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("MUJOCO_GL", "egl")
# A private $H2R_HOME from the first import, so that collection (e.g. parametrising over encoders.names())
# never sees the user's own cards in ~/.cache/h2r/cards; the session fixture below gives the tests theirs.
os.environ["H2R_HOME"] = tempfile.mkdtemp(prefix="h2r_collect_")
atexit.register(shutil.rmtree, os.environ["H2R_HOME"], ignore_errors=True)
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "2")
# `--workers auto` runs the envs in one process per torch thread; the suite runs them in-process (spawning
# workers for every small CLI cell costs more than it saves) and tests the workers in tests/eval/test_envpool.py.
os.environ.setdefault("H2R_WORKERS", "1")

import gymnasium as gym
import pytest
import torch

import h2r_envs  # noqa: F401  (registers the ids)

#: `make test` runs the suite in 2 pytest-xdist workers on this 2-core machine (one core each: most
#: tests are single-threaded Python, imports and software rendering); torch gets one thread per worker,
#: since two processes of two OpenMP threads on two cores slow each other 3-5x. Serially, two threads.
TORCH_THREADS = 1 if os.environ.get("PYTEST_XDIST_WORKER") else 2
torch.set_num_threads(TORCH_THREADS)


def pytest_collection_modifyitems(config, items):
    """Tests marked ``gpu`` are skipped, with the reason, where torch sees no CUDA device."""
    if torch.cuda.is_available():
        return
    skip = pytest.mark.skip(reason="no CUDA device (torch.cuda.is_available() is False)")
    for item in items:
        if "gpu" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def _torch_threads():
    """Every test starts with the suite's thread count (an in-process CLI call sets it to the cores)."""
    torch.set_num_threads(TORCH_THREADS)


def h2r_ids() -> list[str]:
    """Every registered h2r/ id, read from Gymnasium's registry (not a hand list)."""
    return sorted(i for i in gym.registry if i.startswith("h2r/"))


def cli_in_process(args: list[str], capsys):
    """``h2r-eval ARGS`` in this process (a subprocess costs ~10 s of imports here): its exit code, with
    argparse's ``SystemExit`` turned into one, and what it printed (``capsys.readouterr()``)."""
    from h2r_eval.cli import main

    try:
        rc = main(args)
    except SystemExit as exit_:
        rc = exit_.code
    return rc, capsys.readouterr()


def one_per_suite(ids: list[str]) -> list[str]:
    """The first id of each suite among ``ids``, in order."""
    return [p.values[0] for p in per_suite_params(ids) if not p.marks]


def per_suite_params(cases: list, ids: list[str] | None = None, *, env_id_of=lambda case: case,
                     variant_of=lambda case: "") -> list:
    """``cases`` as pytest params: the first case of each suite (and variant) in the default run, the
    others marked ``slow`` -- ``make test-all`` runs every id; the ids of a suite share its simulator
    and code, and the costly per-id tests would otherwise take most of the default suite's time."""
    from h2r_envs.specs import get_spec

    seen: set[tuple[str, str]] = set()
    out = []
    for case, name in zip(cases, ids or [str(c) for c in cases]):
        key = (get_spec(env_id_of(case)).suite, variant_of(case))
        marks = () if key not in seen else pytest.mark.slow
        seen.add(key)
        out.append(pytest.param(*(case if isinstance(case, tuple) else (case,)), id=name, marks=marks))
    return out


@pytest.fixture(scope="session", autouse=True)
def h2r_home(tmp_path_factory):
    home = tmp_path_factory.mktemp("h2r_home")
    old = os.environ.get("H2R_HOME")
    os.environ["H2R_HOME"] = str(home)
    yield home
    if old is None:
        os.environ.pop("H2R_HOME", None)
    else:
        os.environ["H2R_HOME"] = old


def assert_same_episodes(ours: list[dict], theirs: list[dict]) -> None:
    """The same per-episode outcomes: discrete fields exactly, float fields (return, metrics) to 1e-9.

    Two evaluations of one policy may differ in the last bit of a float: torch's CPU kernels can take
    another code path for an input buffer's memory alignment, which moves an action by one ulp."""
    assert len(ours) == len(theirs)
    for a, b in zip(ours, theirs):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], float) and isinstance(b[k], float):
                assert a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-12), (k, a, b)
            else:
                assert a[k] == b[k], (k, a, b)
