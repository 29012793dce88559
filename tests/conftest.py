"""Test-wide settings: a private $H2R_HOME, EGL rendering and capped threads."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "2")

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402

import h2r_envs  # noqa: E402,F401  (registers the ids)

torch.set_num_threads(2)


def h2r_ids() -> list[str]:
    """Every registered h2r/ id, read from Gymnasium's registry (not a hand list)."""
    return sorted(i for i in gym.registry if i.startswith("h2r/"))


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
