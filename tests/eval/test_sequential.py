"""Sequential evaluation: the mixture SPRT on discordant pairs, its anytime validity (Ville), its
curtailment, the replay on episodes already run, and ``h2r-eval --encoder A,B --until-decided``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from h2r_eval.sequential import decide, log_e_value, replay
from tests.conftest import cli_in_process


def test_e_value_closed_form():
    assert log_e_value(0, 0) == 0.0
    assert math.exp(log_e_value(0, 7)) == pytest.approx(2 ** 7 / 8)  # 2^7 * 7! / 8!
    assert math.exp(log_e_value(3, 3)) == pytest.approx(2 ** 6 * 6 * 6 / 5040)
    assert log_e_value(2, 9) == pytest.approx(log_e_value(9, 2)), "symmetric: a two-sided test"


def test_decided_curtailed_or_going_on():
    assert not decide(0, 10, 100).stop  # E = 2^10 / 11 = 93 < 100
    d = decide(0, 11, 100)  # 2^11 / 12 = 171
    assert d.stop and d.decided and d.e_value == pytest.approx(2 ** 11 / 12)
    d = decide(0, 0, 7)  # even 7 one-way pairs reach only 2^7 / 8 = 16
    assert d.stop and not d.decided and "could not" in d.reason
    assert decide(2, 3, 0).stop and not decide(2, 3, 0).decided


def test_anytime_validity_under_the_null():
    """Checked after every pair of 300, the test crosses 1 / alpha in at most alpha of the null sequences."""
    rng = np.random.default_rng(0)
    alpha, crossed = 0.05, 0
    for _ in range(2000):
        b = np.cumsum(rng.random(300) < 0.5)
        a = np.arange(1, 301) - b
        crossed += any(log_e_value(int(x), int(y)) >= -math.log(alpha) for x, y in zip(a, b))
    assert crossed / 2000 <= alpha + 0.01


def test_replay_stops_where_the_flag_would():
    better = [(False, True)] * 50  # every pair B-only
    k, d = replay(better, cells=1, block=5)
    assert d.decided and k == 15  # looks at 5, 10 (E = 2^10 / 11 = 93 < 100) and 15 (E = 2^15 / 16)
    same = [(True, True)] * 50
    k, d = replay(same, cells=1, block=5)
    assert not d.decided and k < 50, "no discordant pair: curtailed once 1/alpha is out of reach"


def test_until_decided_stops_a_run_early(tmp_path, capsys):
    results = tmp_path / "results"
    rc, out = cli_in_process(["--encoder", "oracle-state,random-vit-tiny", "--suite", "cortexbench", "--tasks",
                              "ButtonPress", "--policy", "bc", "--preset", "smoke", "--preset-option",
                              "n_eval_episodes=12", "--until-decided", "--results", str(results), "--no-progress",
                              "--workers", "1"], capsys)
    assert rc == 0, out.err
    import json

    files = sorted((results / "runs").glob("*.json"))
    assert len(files) == 2
    for f in files:
        data = json.loads(f.read_text())
        assert data["config"]["until_decided"] is True and data["complete"]
        (cell,) = data["results"]["h2r/CortexBench-ButtonPress-v0"].values()
        assert "partial" not in cell and len(cell["episodes"]) < 12
        assert cell["stopped_early"]["of"] == 12 and cell["stopped_early"]["episodes"] == len(cell["episodes"])
    assert "--until-decided:" in out.out and "MDE" in out.out
    rc, out = cli_in_process(["--encoder", "oracle-state", "--suite", "cortexbench", "--preset", "smoke",
                              "--until-decided", "--results", str(results)], capsys)
    assert rc == 2 and "two encoders" in out.err
