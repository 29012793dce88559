"""Expert plans: snapshot / restore is exact, a plan leaves the episode as it was, and DP / ACT learn
their action chunks from the plans."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from h2r_envs import experts
from h2r_eval.data import DemoStore, record_episode

ENV = "h2r/UR5Gripper-PickCube-v0"
STEPS = 5


@pytest.fixture(scope="module")
def env():
    e = gym.make(ENV, obs_mode="state", max_episode_steps=60)
    yield e
    e.close()


def test_restore_returns_to_the_snapshot_exactly(env):
    """Steps after a restore are the steps that followed the snapshot, bit for bit; so are the steps of
    an episode whose state was saved, changed and restored (robosuite's observations included)."""
    base, expert = env.unwrapped, experts.make(ENV)
    obs, info = env.reset(seed=3)
    expert.reset(env)
    for _ in range(20):
        obs, _, _, _, info = env.step(expert(obs, info))
    saved = base.snapshot()
    actions = np.random.default_rng(0).uniform(-1, 1, (10, *env.action_space.shape)).astype(np.float32)

    def roll():
        states = []
        for a in actions:
            base.simulate(a)
            states.append(base.privileged_state())
        return np.stack(states)

    first = roll()
    base.restore(saved)
    np.testing.assert_array_equal(roll(), first)
    base.restore(saved)
    np.testing.assert_array_equal(base.privileged_state(), obs)
    after = [env.step(expert(None, info))[0] for _ in range(10)]

    twin = gym.make(ENV, obs_mode="state", max_episode_steps=60)
    o, i = twin.reset(seed=3)
    twin_expert = experts.make(ENV)
    twin_expert.reset(twin)
    for _ in range(20):
        o, _, _, _, i = twin.step(twin_expert(o, i))
    np.testing.assert_array_equal(np.stack(after), np.stack([twin.step(twin_expert(None, i))[0] for _ in range(10)]))
    twin.close()


def test_plans_do_not_change_the_episode_and_equal_the_next_labels_without_noise(env):
    """With ``plan_steps`` the recorded episode is the one without (the look-ahead is undone); a
    noise-free demo's plan from step t is its own next labels; a noisy one's plan starts with the label
    and then differs from the noisy demo's next labels."""
    plain = record_episode(env, experts.make(ENV), 0)
    planned = record_episode(env, experts.make(ENV), 0, plan_steps=STEPS)
    for key, value in plain.arrays().items():
        np.testing.assert_array_equal(planned.arrays()[key], value, err_msg=key)
    assert planned.plans.shape == (len(plain), STEPS, plain.actions.shape[1])
    T = len(plain)
    for k in range(STEPS):
        np.testing.assert_allclose(planned.plans[: T - k, k], plain.actions[k:], atol=1e-6, err_msg=f"plan row {k}")

    noisy = record_episode(env, experts.make(ENV), 0, action_noise=0.2, plan_steps=STEPS)
    again = record_episode(env, experts.make(ENV), 0, action_noise=0.2)
    np.testing.assert_array_equal(noisy.state, again.state)  # the noise stream is not consumed by plans
    np.testing.assert_array_equal(noisy.plans[:, 0], noisy.actions)
    n = len(noisy) - STEPS
    assert np.abs(noisy.plans[:n, 1:] - np.stack([noisy.actions[k:n + k] for k in range(1, STEPS)], 1)).max() > 0.05


def test_plans_are_stored_keyed_and_refused_for_an_expert_that_cannot_plan(tmp_path):
    store = DemoStore(tmp_path)
    kwargs = {"cameras": ("front",), "image_size": 32, "progress": False, "env_options": {"obs_mode": "state"}}
    planned, _ = store.record(ENV, [0], plan_steps=STEPS, **kwargs)
    plain, _ = store.record(ENV, [0], **kwargs)
    assert planned.meta["plan_steps"] == STEPS and "plan_steps" not in plain.meta
    assert planned.directory != plain.directory
    assert planned.episode(0).plans.shape[1] == STEPS and plain.episode(0).plans is None

    other = "h2r/CortexBench-Assembly-v0"  # MetaWorld's scripted policy: not declared to label any state
    assert not experts.make(other).labels_any_state
    env = gym.make(other, obs_mode="state")
    with pytest.raises(ValueError, match="cannot plan from the states it visits"):
        next(iter(experts.run_expert(env, experts.make(other), 0, plan_steps=STEPS)))
    env.close()


def test_chunk_windows_come_from_the_plans():
    """DP's window at frame t: the label at t-1, then the plan made at t; past the plan's end, padding
    that holds its last action. Without plans: the demo's own labels, as lerobot's windows."""
    from types import SimpleNamespace

    from h2r_eval.policies.sample_windows import TrainingFrames, demo_norms

    T, P, A = 6, 3, 2
    actions = np.arange(T * A, dtype=np.float32).reshape(T, A)
    plans = 100 + np.arange(T * P * A, dtype=np.float32).reshape(T, P, A)
    plans[4, 2] = np.nan  # the plan made at frame 4 ends after two actions
    ep = {"agent_pos": np.zeros((T, 1), np.float32), "features": np.zeros((T, 3), np.float32), "actions": actions}
    cfg = SimpleNamespace(n_obs=2, horizon_steps=5, obs_time_axis=True)
    plain = TrainingFrames([ep], cfg, demo_norms([ep]))  # actions as they are (no action standardiser)
    planned = TrainingFrames([ep, {**ep, "plans": plans}], cfg, demo_norms([ep]))
    t = 4
    got = planned.batch(np.array([T + t]))  # the second episode's frame t
    want = [actions[3], plans[4, 0], plans[4, 1], plans[4, 1], plans[4, 1]]
    np.testing.assert_array_equal(got["action"][0].numpy(), np.stack(want))
    assert got["action_is_pad"][0].tolist() == [False, False, False, True, True]
    first = planned.batch(np.array([T]))
    assert first["action_is_pad"][0].tolist() == [True, False, False, False, True]
    np.testing.assert_array_equal(first["action"][0, 1:4].numpy(), plans[0])
    lerobot = plain.batch(np.array([t]))
    np.testing.assert_array_equal(lerobot["action"][0].numpy(), actions[[3, 4, 5, 5, 5]])
    assert lerobot["action_is_pad"][0].tolist() == [False, False, False, True, True]


def test_a_dagger_episode_carries_the_experts_plans_from_the_policys_states(env):
    """``policy`` runs (DAgger's rounds): each visited state gets the expert's label and its plan from
    there, and the episode is the one without plans."""
    def policy(obs, state):
        return np.full(env.action_space.shape, 0.3, np.float32)

    plain = record_episode(env, experts.make(ENV), 1, policy=policy)
    planned = record_episode(env, experts.make(ENV), 1, policy=policy, plan_steps=STEPS)
    np.testing.assert_array_equal(planned.state, plain.state)
    np.testing.assert_array_equal(planned.plans[:, 0], plain.actions)
    assert np.isfinite(planned.plans[: len(plain) - STEPS]).all()


def test_frames_after_a_restore_are_the_snapshots():
    """The cameras draw the restored state (the env rebinds them to the restored simulator data)."""
    env = gym.make(ENV, image_size=48)
    base = env.unwrapped
    obs, _ = env.reset(seed=0)
    saved = base.snapshot()
    for a in np.random.default_rng(1).uniform(-1, 1, (10, *env.action_space.shape)).astype(np.float32):
        base.simulate(a)
    moved = base.render_pixels()
    base.restore(saved)
    for cam, frame in base.render_pixels().items():
        assert not np.array_equal(moved[cam], frame)
        np.testing.assert_array_equal(frame, obs["pixels"][cam])
    env.close()
