"""The menagerie habit for every MJCF file we ship under ``h2r_envs/assets``: it compiles, steps a second
under random joint torques with no MuJoCo warning, and its folder says how it was made."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
import pytest

ASSETS = Path(str(resources.files("h2r_envs") / "assets"))


@pytest.mark.parametrize("path", sorted(ASSETS.rglob("*.xml")), ids=lambda p: p.name)
def test_every_shipped_mjcf_compiles_and_steps_a_second_under_random_torques(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    # hinged objects from their open start (the upper limit); an actuated model (the LEAP hand) from
    # the middle of its ranges, its servos holding the middle
    mid = model.jnt_range.mean(axis=1)
    data.qpos[:] = model.jnt_range[:, 1] if model.nu == 0 else mid
    data.ctrl[:] = mid[model.actuator_trnid[:, 0]] if model.nu else 0.0
    rng = np.random.default_rng(0)
    for _ in range(int(1.0 / model.opt.timestep)):
        data.qfrc_applied[:] = rng.uniform(-0.5, 0.5, model.nv)
        mujoco.mj_step(model, data)
    assert sum(w.number for w in data.warning) == 0
    assert np.isfinite(data.qpos).all()
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    assert ((data.qpos >= lo - 0.05) & (data.qpos <= hi + 0.05)).all(), "every joint stays in its range"


def test_every_asset_folder_says_how_it_was_made():
    for folder in {p.parent for p in ASSETS.rglob("*.xml")}:
        text = (folder / "README.md").read_text()
        assert "JointCondition" in text or "published" in text
