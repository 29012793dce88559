"""The distilled positive controls and the state probe: training frames come from demo seeds only
(never an evaluation seed, never the probe's held-out seeds), every fraction is its own resumable
run, the card loads as an encoder, and the probe reads cached features only."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import encoders
from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval import distill as distill_module
from h2r_eval.data import DemoSet
from h2r_eval.distill import SMOKE_RECIPE, distill, distill_seeds, encoder_name
from h2r_eval.presets import get_preset
from h2r_eval.probe import probe, probe_split, ridge_r2
from h2r_eval.rollout import EVAL_SEED_BASE
from tests.conftest import cli_in_process


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """distilled-vit-tiny on CortexBench at the smoke recipe, fractions 0.5 (5 steps) and 1 (10 steps);
    every demo seed whose episode file was opened meanwhile."""
    opened = []
    original = DemoSet.episode

    def spy(self, seed):
        opened.append((self.env_id, seed))
        return original(self, seed)

    DemoSet.episode = spy
    try:
        half = distill("cortexbench", 0.5, recipe=SMOKE_RECIPE, progress=False, log=lambda s: None)
        full = distill("cortexbench", 1.0, recipe=SMOKE_RECIPE, progress=False, log=lambda s: None)
    finally:
        DemoSet.episode = original
    return half, full, opened


def test_no_evaluation_seed_and_no_held_out_seed_trains_the_encoder(built):
    half, full, opened = built
    n_run = get_preset("smoke").n_demos
    _fit, held = probe_split(n_run)
    train = distill_seeds(SMOKE_RECIPE, n_run)
    assert set(held).isdisjoint(train) and all(0 <= s < EVAL_SEED_BASE for s in train)
    assert all(seed < EVAL_SEED_BASE for _, seed in opened), "an evaluation seed's frame was read"
    for report in (half, full):
        assert all(seeds == train for seeds in report["demo_seeds"].values())
    card = encoders.make(full["name"]).name
    text = Path(full["card"]).read_text()
    assert card == "distilled-vit-tiny-cortexbench-f1" and "never an evaluation seed" in text
    assert all(f"{env} seeds {','.join(map(str, train))}" in text for env in full["demo_seeds"])
    assert set(full["heldout_r2"]) == set(full["demo_seeds"])


def test_each_fraction_is_its_own_resumable_run(built, h2r_home):
    from h2r_eval.distill import Distiller, load_frames

    half, full, _ = built
    assert (half["step"], full["step"]) == (5, 10)
    assert {encoder_name("cortexbench", f) for f in (0.5, 1.0)} <= set(encoders.names())
    again = distill("cortexbench", 1.0, recipe=SMOKE_RECIPE, progress=False, log=lambda s: None)
    assert again["cached"] and again["sha256"] == full["sha256"]
    enc = encoders.make(full["name"])
    random = encoders.make("random-vit-tiny", input_size=enc.input_size)
    assert (enc.dim, enc.input_size, enc.pooling) == (random.dim, random.input_size, random.pooling)
    assert enc.fingerprint != random.fingerprint
    # the frozen blocks are random-vit-tiny's own
    frozen = {k: v for k, v in random.model.state_dict().items() if k.startswith("blocks.0.")}
    assert all(np.array_equal(v.numpy(), enc.model.state_dict()[k].numpy()) for k, v in frozen.items())
    # killed at step 4 of 10: the rerun resumes there and ends with the weights of the uninterrupted run
    run_dir = h2r_home / "pretrain" / "distilled-vit-tiny-cortexbench" / "f1"
    outputs = (h2r_home / "weights" / f"{full['name']}.safetensors", h2r_home / "cards" / f"{full['name']}.toml")
    for p in (*run_dir.iterdir(), *outputs):
        p.unlink()
    tasks, size = load_frames("cortexbench", SMOKE_RECIPE, progress=False)
    partial = Distiller("cortexbench", SMOKE_RECIPE, tasks, size, 10, run_dir, progress=False)
    for _ in range(4):
        partial.train_step()
    partial.save_state()
    lines = []
    resumed = distill("cortexbench", 1.0, recipe=SMOKE_RECIPE, progress=False, log=lines.append)
    assert "step 4 -> 10 (resumed)" in lines[0] and resumed["sha256"] == full["sha256"]


def test_task_frame_targets_drop_velocities_and_sign_flips():
    from h2r_envs.cortexbench.env import CortexBenchEnv
    from h2r_envs.taskframe import quaternion_outer

    q = np.array([0.6, 0.0, 0.8, 0.0], np.float32)
    assert np.allclose(quaternion_outer(q), quaternion_outer(-q))
    state = np.arange(39, dtype=np.float32)[None]
    out = CortexBenchEnv.task_frame(state)
    assert out.shape == (1, 33)
    assert np.allclose(out[0, :7], np.arange(7)) and np.allclose(out[0, -3:], [36, 37, 38])
    assert not np.isin(np.arange(18, 36), out).any(), "the previous-frame copy is left out"


def test_bad_input_is_one_line_and_writes_nothing(capsys, h2r_home):
    before = sorted(str(p) for p in h2r_home.rglob("*"))
    for args in (["--suite", "nosuch"], ["--suite", "cortexbench", "--fraction", "0"],
                 ["--suite", "cortexbench", "--fraction", "1.5"], [],
                 ["--suite", "cortexbench", "--env-option", "nosuch=1"]):
        rc, out = cli_in_process(["pretrain", "--preset", "distilled-vit-tiny", *args, "--no-progress"], capsys)
        assert rc == 2 and out.out == "" and len(out.err.strip().splitlines()) == 1, (args, out)
    rc, out = cli_in_process(["pretrain", "--preset", "smoke", "--suite", "cortexbench"], capsys)
    assert rc == 2 and "distilled-vit-tiny" in out.err
    assert sorted(str(p) for p in h2r_home.rglob("*")) == before
    with pytest.raises(UnknownNameError):
        distill("nosuch", recipe=SMOKE_RECIPE)
    with pytest.raises(ConfigError, match="0 is random-vit-tiny"):
        distill_module.check_fraction(0)


def test_ridge_probe_scores_signal_and_noise():
    rng = np.random.default_rng(0)
    w = rng.normal(size=(8, 3))
    xs = [rng.normal(size=(40, 8)) for _ in range(6)]
    ys = [x @ w + 0.05 * rng.normal(size=(40, 3)) for x in xs]
    assert ridge_r2(xs[:4], ys[:4], np.concatenate(xs[4:]), np.concatenate(ys[4:])) > 0.95
    noise = [rng.normal(size=(40, 3)) for _ in range(6)]
    assert ridge_r2(xs[:4], noise[:4], np.concatenate(xs[4:]), np.concatenate(noise[4:])) < 0.1
    assert probe_split(15) == (list(range(12)), [12, 13, 14]) and probe_split(30)[1] == list(range(24, 30))


def test_probe_reads_the_cache_and_says_which_command_fills_it(built, capsys, h2r_home):
    _, full, _ = built
    smoke = get_preset("smoke")
    features = h2r_home / "features"
    before = sorted(str(p) for p in features.rglob("*")) if features.exists() else []
    with pytest.raises(ConfigError, match="--encode"):
        probe(["random-vit-tiny"], "cortexbench", preset=smoke, tasks=["Assembly"])
    assert (sorted(str(p) for p in features.rglob("*")) if features.exists() else []) == before
    result = probe(["oracle-state", "random-vit-tiny", full["name"]], "cortexbench", preset=smoke, tasks=["Assembly"],
                   encode=True, progress=False)
    r2 = {e: result.mean(e) for e in result.r2}
    assert r2["oracle-state"] > 0.9 > r2["random-vit-tiny"], r2
    # now cached: the CLI reads it and prints one row per encoder
    rc, out = cli_in_process(["probe", "--encoder", "oracle-state,random-vit-tiny", "--suite", "cortexbench",
                              "--tasks", "Assembly", "--preset", "smoke", "--no-progress"], capsys)
    assert rc == 0 and "| oracle-state |" in out.out and "| random-vit-tiny |" in out.out
    rc, out = cli_in_process(["probe", "--encoder", "nosuch", "--suite", "cortexbench", "--preset", "smoke"], capsys)
    assert rc == 2 and len(out.err.strip().splitlines()) == 1
