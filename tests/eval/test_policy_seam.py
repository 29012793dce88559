"""The policy seam: every registered policy trains, saves and reloads to identical actions; a toy policy
registered from a module of its own trains and evaluates through the harness with no other edit."""

from __future__ import annotations

import re
import sys
import textwrap

import numpy as np
import pytest
import torch

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval.pipeline import RunRequest, run
from h2r_eval.policies import get_policy, load_actor, policy_names, register_policy, unregister_policy
from h2r_eval.policies.base import CARD_FILE, TrainContext
from h2r_eval.presets import PRESETS

#: A policy in one temporary module: least squares from features + proprioception to actions.
TOY_POLICY = '''
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from h2r_eval.policies import register_policy
from h2r_eval.policies.base import Actor, PolicyConfig, PolicySpec, write_card


@dataclass(frozen=True)
class RidgeConfig(PolicyConfig):
    ridge: float = 1e-3
    """L2 penalty."""


class RidgeActor(Actor):
    def __init__(self, weights, config, losses=()):
        self.weights, self.config, self.losses = weights, config, list(losses)

    def reset(self, n):
        pass

    def act(self, slots, obs, agent_pos):
        x = np.concatenate([obs, agent_pos, np.ones((len(slots), 1))], axis=1)
        return np.tanh(x @ self.weights).astype(np.float32)

    def save(self, path):
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        np.save(path / "weights.npy", self.weights)
        return write_card(path, "ridge", self.config)


def train(episodes, config, seed, context):
    x = np.concatenate([np.concatenate([e["features"], e["agent_pos"], np.ones((len(e["actions"]), 1))], axis=1)
                        for e in episodes])
    y = np.arctanh(np.clip(np.concatenate([e["actions"] for e in episodes]), -0.99, 0.99))
    w = np.linalg.solve(x.T @ x + config.ridge * np.eye(x.shape[1]), x.T @ y)
    return RidgeActor(w, config, losses=[float(np.mean((x @ w - y) ** 2))])


def load(path, card, encoder=None):
    return RidgeActor(np.load(Path(path) / "weights.npy"), SPEC.make_config((card["config"], True)))


SPEC = register_policy(PolicySpec("ridge", RidgeConfig, train, load, summary="least squares (a test policy)"))
'''


def _episodes(rng, n=3, t=24, d=6, a=2):
    return [{"features": rng.normal(size=(t, d)).astype(np.float32), "agent_pos": rng.normal(size=(t, 2)).astype(np.float32),
             "actions": np.tanh(rng.normal(size=(t, a))).astype(np.float32)} for _ in range(n)]


def _rollout(actor, steps, n=2, seed=123):
    rng = np.random.default_rng(0)
    torch.manual_seed(seed)
    actor.reset(n)
    return np.stack([actor.act(list(range(n)), rng.normal(size=(n, 6)).astype(np.float32),
                               rng.normal(size=(n, 2)).astype(np.float32)) for _ in range(steps)])


@pytest.mark.parametrize("name", policy_names())
def test_every_policy_trains_saves_and_reloads_to_identical_actions(name, tmp_path):
    spec = get_policy(name)
    config = spec.make_config(*PRESETS["smoke"].policy_layers(name))
    if config.reads != "features":
        pytest.skip(f"{name}'s defaults read {config.reads}")
    actor = spec.train(_episodes(np.random.default_rng(1)), config, 0, TrainContext(progress=False))
    assert actor.losses and all(np.isfinite(actor.losses))
    path = actor.save(tmp_path / name)
    assert (path / CARD_FILE).is_file()
    reloaded = load_actor(path)
    assert reloaded.reads == actor.reads == "features"
    a, b = _rollout(actor, 10), _rollout(reloaded, 10)
    assert a.shape == (10, 2, 2) and np.isfinite(a).all()
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, _rollout(spec.train(_episodes(np.random.default_rng(2)), config, 0,
                                                     TrainContext(progress=False)), 10)), "other demos, other policy"


@pytest.mark.parametrize("name", policy_names())
def test_every_policy_rejects_an_unknown_option(name):
    with pytest.raises(ConfigError, match=f"policy '{name}' has no option 'colour'"):
        get_policy(name).make_config(({"colour": "red"}, True))


def test_unknown_policy_names_the_closest():
    with pytest.raises(UnknownNameError, match="did you mean 'act'"):
        get_policy("actt")


@pytest.fixture
def toy_policy(tmp_path, monkeypatch):
    (tmp_path / "toy_policy.py").write_text(textwrap.dedent(TOY_POLICY))
    monkeypatch.syspath_prepend(str(tmp_path))
    import toy_policy  # noqa: F401  (registers "ridge")

    yield "ridge"
    unregister_policy("ridge")
    sys.modules.pop("toy_policy", None)


def test_a_toy_policy_trains_and_evaluates_through_the_harness(toy_policy, tmp_path):
    request = RunRequest(encoder="oracle-state", suite="cortexbench", policy=toy_policy, preset=PRESETS["smoke"],
                         tasks=["ButtonPress"], results_dir=tmp_path, save_policies=tmp_path / "saved",
                         policy_options={"ridge": 0.01}, progress=False)
    record = run(request)
    cell = record.data["results"]["h2r/CortexBench-ButtonPress-v0"]["0"]
    assert [e["seed"] for e in cell["episodes"]] == [100000, 100001] and cell["final_train_loss"] >= 0
    assert record.data["config"]["policy_settings"]["h2r/CortexBench-ButtonPress-v0"] == {"ridge": 0.01}
    assert load_actor(tmp_path / "saved" / record.id / "ButtonPress-seed0").config.ridge == 0.01


@pytest.mark.parametrize("option,needle", [
    ({"epochs": "abc"}, "option epochs='abc': must be a whole number"),
    ({"history_window": 1.5}, "option history_window=1.5: must be a whole number"),
    ({"batch_size": 1e9}, "option batch_size=1000000000.0: must be a whole number"),
    ({"lr": float("nan")}, "option lr=nan: must be a finite number"),
    ({"lr": 1e300}, "0 < lr <= 1"),
    ({"hidden_sizes": "x"}, "option hidden_sizes='x': must be a list"),
    ({"hidden_sizes": ["x"]}, "option hidden_sizes=('x',): item 0: must be a whole number"),
    ({"normalize_actions": "maybe"}, "option normalize_actions='maybe': must be true or false"),
    ({"epochs": True}, "must be a whole number"),
])
def test_an_option_of_the_wrong_type_or_range_is_one_clear_error(option, needle):
    with pytest.raises(ConfigError, match=re.escape(needle)):
        get_policy("bc").make_config((option, True))


def test_options_of_the_right_type_pass():
    options = {"epochs": 3, "lr": 1, "hidden_sizes": [8, 8], "normalize_actions": True}
    config = get_policy("bc").make_config((options, True))
    assert (config.epochs, config.lr, config.hidden_sizes, config.normalize_actions) == (3, 1, (8, 8), True)
    dp = get_policy("dp").make_config(({"lr": None, "epochs": 2}, True))
    assert dp.lr is None and dp.epochs == 2
    with pytest.raises(ConfigError, match="option lr='fast': must be a number"):
        get_policy("dp").make_config(({"lr": "fast"}, True))


BUDGETED_TOY = '''
from dataclasses import dataclass

from h2r_eval.policies import register_policy
from h2r_eval.policies.base import PolicyConfig, PolicySpec


@dataclass(frozen=True)
class ChunkyConfig(PolicyConfig):
    epochs: int = 7
    """A budget field, as the built-in policies have."""


def train(episodes, config, seed, context):
    raise NotImplementedError


SPEC = register_policy(PolicySpec("chunky", ChunkyConfig, train, train, summary="a test policy", family="chunked"))
'''


def test_a_toy_policy_gets_the_suites_budgets_for_its_family(tmp_path, monkeypatch):
    """Suites budget training by policy family, never by policy name: a plugin of the chunked family takes
    the UR5 replicas' 300 paper epochs with no edit, and its presence changes no built-in policy's run."""
    from h2r_envs import get_spec
    from h2r_eval.pipeline import Run

    (tmp_path / "chunky_policy.py").write_text(textwrap.dedent(BUDGETED_TOY))
    monkeypatch.syspath_prepend(str(tmp_path))
    before = Run(RunRequest(encoder="oracle-state", suite="ur5gripper", policy="dp", preset=PRESETS["paper"],
                            tasks=["PickCube"], results_dir=tmp_path)).record.id
    import chunky_policy  # noqa: F401  (registers "chunky")

    try:
        spec = get_spec("h2r/UR5Gripper-PickCube-v0")
        request = RunRequest(encoder="oracle-state", suite="ur5gripper", policy="chunky", preset=PRESETS["paper"],
                             tasks=["PickCube"])
        assert request.policy_config(spec).epochs == 300  # the suite's budget for chunked policies
        quick = RunRequest(encoder="oracle-state", suite="ur5gripper", policy="chunky", preset=PRESETS["quick"],
                           tasks=["PickCube"])
        assert quick.policy_config(spec).epochs == 7  # no budget declared there: the policy's own default
        after = Run(RunRequest(encoder="oracle-state", suite="ur5gripper", policy="dp", preset=PRESETS["paper"],
                               tasks=["PickCube"], results_dir=tmp_path)).record.id
        assert after == before
    finally:
        unregister_policy("chunky")
        sys.modules.pop("chunky_policy", None)


def test_a_task_budgeting_by_policy_name_or_a_policy_of_no_family_is_refused():
    from dataclasses import replace

    from h2r_envs import get_spec

    spec = get_spec("h2r/UR5Gripper-PickCube-v0")
    with pytest.raises(ConfigError, match=r"keys must be policy families \(per-step, chunked or \*\), got \['dp'\]"):
        replace(spec, preset_overrides={"paper": {"training": {"dp": {"epochs": 1}}}}).validate()
    with pytest.raises(ConfigError, match="family must be one of per-step, chunked"):
        register_policy(replace(get_policy("bc"), name="odd", family="recurrent"))
