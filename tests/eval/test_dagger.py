"""DAgger (``--demos expert+dagger:R``): the policy's actions run, the expert's are the labels, each round
is a demo-store entry of its own, the run's id and protocol say so, and bad requests are refused."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from h2r_base.errors import ConfigError
from h2r_envs import experts
from h2r_eval.dagger import dagger_rounds
from h2r_eval.data import DemoSet, DemoStore, record_episode
from h2r_eval.presets import get_preset

ENV = "h2r/DualUR5e-StackBlocks-v0"


def test_the_round_count_is_parsed_and_checked():
    assert dagger_rounds("expert") is None and dagger_rounds("robomimic:x.hdf5") is None
    assert dagger_rounds("expert+dagger:3") == 3
    for bad in ("expert+dagger:0", "expert+dagger:21", "expert+dagger:x", "expert+dagger:"):
        with pytest.raises(ConfigError, match="ROUNDS in 1..20"):
            dagger_rounds(bad)


def test_the_policy_runs_and_the_expert_labels_what_it_visits():
    env = gym.make(ENV, obs_mode="state", max_episode_steps=30)
    expert = experts.make(ENV)
    executed = []

    def still(obs, state):  # a policy that holds every arm where it is
        executed.append(state)
        return np.zeros(env.action_space.shape, np.float32)

    ep = record_episode(env, expert, 4, policy=still)
    plain = record_episode(env, experts.make(ENV), 4)
    assert len(ep) == 30 and not ep.succeeded and ep.pixels == {}  # the still policy ran to the limit
    assert np.abs(ep.actions).max() > 0.1  # ... while the expert kept asking to move
    np.testing.assert_array_equal(ep.state, np.stack(executed))
    np.testing.assert_array_equal(ep.actions[0], plain.actions[0])  # the same first state, the same label
    np.testing.assert_array_equal(ep.agent_pos[0], plain.agent_pos[0])
    # a fresh expert bound at a visited state gives the recorded label (the expert keeps no memory)
    env.reset(seed=4)
    for _ in range(10):
        env.step(np.zeros(env.action_space.shape, np.float32))
    fresh = experts.make(ENV)
    fresh.reset(env)
    np.testing.assert_allclose(fresh(None, {}), ep.actions[10], atol=1e-6)
    env.close()

    cortex = "h2r/CortexBench-ButtonPress-v0"
    with pytest.raises(ValueError, match="cannot label"):
        next(iter(experts.run_expert(gym.make(cortex, obs_mode="state"), experts.make(cortex), 0, policy=still)))


def test_a_task_whose_expert_keeps_phases_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    from h2r_eval.cli import main

    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    code = main(["--encoder", "oracle-state", "--suite", "cortexbench", "--policy", "bc", "--preset", "smoke",
                 "--demos", "expert+dagger:2", "--results", str(tmp_path / "results"), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.count("\n") == 0
    assert "keeps phases" in err and "dualfranka, dualur5e" in err
    assert not (tmp_path / "results").exists() and not (tmp_path / "home" / "demos").exists()


def _request(tmp_path, demos):
    from h2r_eval.pipeline import RunRequest

    return RunRequest(encoder="oracle-state", suite="dualur5e", policy="bc", preset=get_preset("smoke"),
                      tasks=["StackBlocks"], results_dir=tmp_path / "results", demos=demos, progress=False,
                      demo_store=DemoStore(tmp_path / "demos"))


def _rounds(tmp_path) -> dict[int, DemoSet]:
    out = {}
    for meta in (tmp_path / "demos").rglob("meta.json"):
        key = json.loads(meta.read_text()).get("dagger")
        if key:
            out[key["round"]] = DemoSet.from_directory(meta.parent)
    return out


def test_a_dagger_run_records_each_round_resumes_and_keeps_its_own_id(tmp_path):
    from h2r_eval.pipeline import Run, run
    from h2r_eval.report import protocol

    record = run(_request(tmp_path, "expert+dagger:2"))
    cfg, cell = record.data["config"], record.data["results"][ENV]["0"]
    assert cfg["dagger_rounds"] == 2 and "dagger 2 rounds" in protocol(record.data)
    assert len(cell["episodes"]) == 2 and record.data["complete"]
    rounds, limit = _rounds(tmp_path), cfg["preset_settings"][ENV]["max_episode_steps"]
    assert sorted(rounds) == [1, 2]
    demos = DemoSet.from_directory(tmp_path / "demos" / ENV.replace("/", "__") / record.data["fingerprints"]["demo_keys"][ENV])
    for rnd, entry in rounds.items():
        assert entry.seeds == demos.successful_seeds()  # rolled out from every training demo seed
        assert entry.meta["dagger"] == {"demos": demos.directory.name, "run": record.id, "train_seed": 0,
                                        "round": rnd, "pixels": False}
        for ep in entry.episodes():  # the evaluation's step limit; the first label is the demo's first action
            assert 1 <= len(ep) <= limit and ep.pixels == {}
            np.testing.assert_array_equal(ep.actions[0], demos.episode(ep.seed).actions[0])
    steps = sum(len(ep) for entry in rounds.values() for ep in entry.episodes())
    assert record.data["counters"]["dagger_steps"] == steps
    assert record.data["fingerprints"]["dagger"][ENV]["0"] == [rounds[1].fingerprint, rounds[2].fingerprint]

    plain = Run(_request(tmp_path, "expert")).record  # the plain run's file (not run: only its id is compared)
    assert plain.id != record.id and "dagger_rounds" not in plain.data["config"]
    assert "dagger" not in protocol(plain.data)

    # killed after round 2's first episode: the rerun records only the missing one
    record.path.unlink()
    seed = rounds[2].seeds[-1]
    rounds[2].episode_path(seed).unlink()
    again = run(_request(tmp_path, "expert+dagger:2"))
    assert again.id == record.id
    assert again.data["counters"]["dagger_steps"] == _rounds(tmp_path)[2].index[str(seed)]["length"]
