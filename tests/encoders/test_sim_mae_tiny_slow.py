"""End to end (slow): ``h2r-eval pretrain --preset sim-mae-tiny`` builds the default encoder of ``make demo``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import encoders
from h2r_eval.cli import main
from h2r_eval.pretraining import SIM_MAE_TINY_MAX_RATIO


@pytest.mark.slow
def test_sim_mae_tiny_builds_learns_and_is_cached(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("H2R_HOME", str(tmp_path))
    assert main(["pretrain", "--preset", "sim-mae-tiny", "--no-progress"]) == 0
    assert "PASS" in capsys.readouterr().out
    report = json.loads((tmp_path / "pretrain" / "sim-mae-tiny" / "report.json").read_text())
    assert report["steps"] == 800 and report["heldout_ratio"] < SIM_MAE_TINY_MAX_RATIO
    enc = encoders.make("sim-mae-tiny")
    frames = np.random.default_rng(0).integers(0, 256, (2, 112, 112, 3), dtype=np.uint8)
    assert enc.encode(frames).shape == (2, 192)
    assert main(["pretrain", "--preset", "sim-mae-tiny", "--no-progress"]) == 0
    assert "already built" in capsys.readouterr().out
