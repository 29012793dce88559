"""The demo store: exact round trip, resume without re-recording, LeRobotDataset export."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from h2r_envs import experts
from h2r_eval.data import DemoStore, Episode, record_episode

ENV = "h2r/CortexBench-ButtonPress-v0"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    return DemoStore(tmp_path_factory.mktemp("demos"))


def test_round_trip_is_exact(store):
    demo_set, steps = store.record(ENV, [0, 1], cameras=("corner2",), image_size=48, progress=False)
    assert steps > 0
    env = gym.make(ENV, cameras=("corner2",), image_size=48)
    fresh = record_episode(env, experts.make(ENV), 1)
    env.close()
    stored = demo_set.episode(1)
    for key, value in fresh.arrays().items():
        np.testing.assert_array_equal(stored.arrays()[key], value, err_msg=key)
    assert stored.pixels["corner2"].dtype == np.uint8 and stored.pixels["corner2"].shape[1:] == (48, 48, 3)
    assert stored.state.shape == (len(stored), 39) and stored.succeeded
    # the stored state is the state at each frame: frame t was rendered from state t
    assert np.array_equal(stored.agent_pos, stored.state[:, :4])


def test_recording_in_two_workers_writes_the_same_files(store, tmp_path):
    """``workers=2``: the episodes are recorded in spawned processes, byte for byte the one-process files."""
    one, _ = store.record(ENV, [0, 1], cameras=("corner2",), image_size=48, progress=False)
    two, steps = DemoStore(tmp_path).record(ENV, [0, 1, 2], cameras=("corner2",), image_size=48, progress=False,
                                            workers=2)
    assert steps == sum(two.index[str(s)]["length"] for s in (0, 1, 2))
    for seed in (0, 1):
        assert two.index[str(seed)] == one.index[str(seed)]
    assert two.episode(2).succeeded and DemoStore(tmp_path).open(two.meta, [0, 1, 2]).seeds == [0, 1, 2]


def test_more_seeds_reuse_the_recorded_ones(store):
    first, _ = store.record(ENV, [0, 1], cameras=("corner2",), image_size=48, progress=False)
    again, steps = store.record(ENV, [0, 1], cameras=("corner2",), image_size=48, progress=False)
    assert steps == 0 and again.fingerprint == first.fingerprint
    more, steps = store.record(ENV, [0, 1, 2], cameras=("corner2",), image_size=48, progress=False)
    assert steps == len(more.episode(2)) and more.fingerprint != first.fingerprint


def test_killed_recording_resumes_from_an_unindexed_file(store):
    demo_set, _ = store.record(ENV, [0], cameras=("corner2",), image_size=40, progress=False)
    ep = demo_set.episode(0)
    (demo_set.directory / "index.json").unlink()  # as if killed after the episode file was renamed
    again, steps = store.record(ENV, [0], cameras=("corner2",), image_size=40, progress=False)
    assert steps == 0 and again.index["0"]["sha256"] == ep.sha256


def test_lerobot_export_round_trip(store, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from h2r_eval.export import export_lerobot

    demo_set, _ = store.record(ENV, [0, 1], cameras=("corner2",), image_size=48, progress=False)
    export_lerobot(demo_set, tmp_path / "ds", progress=False)
    ds = LeRobotDataset("h2r/test", root=tmp_path / "ds")
    eps = [demo_set.episode(s) for s in (0, 1)]
    assert ds.num_episodes == 2 and len(ds) == sum(len(e) for e in eps)
    item = ds[len(eps[0]) + 3]  # episode 1, frame 3
    img = (item["observation.images.corner2"].permute(1, 2, 0).numpy() * 255).round().astype(np.uint8)
    np.testing.assert_array_equal(img, eps[1].pixels["corner2"][3])
    np.testing.assert_allclose(item["action"].numpy(), eps[1].actions[3])
    np.testing.assert_allclose(item["observation.environment_state"].numpy(), eps[1].state[3])
    assert item["task"] == "press the button down from the top"


def test_export_refuses_an_existing_directory(store, tmp_path):
    from h2r_base.errors import ConfigError
    from h2r_eval.export import export_lerobot

    demo_set, _ = store.record(ENV, [0], cameras=("corner2",), image_size=48, progress=False)
    (tmp_path / "ds").mkdir()
    with pytest.raises(ConfigError, match="already exists"):
        export_lerobot(demo_set, tmp_path / "ds", progress=False)


def test_episode_file_is_plain_npz(store):
    demo_set, _ = store.record(ENV, [0], cameras=("corner2",), image_size=48, progress=False)
    with np.load(demo_set.episode_path(0), allow_pickle=False) as z:  # no pickled objects inside
        assert "pixels/corner2" in z.files and "state" in z.files
    assert isinstance(Episode.from_file(demo_set.episode_path(0)), Episode)


def test_a_truncated_or_changed_demo_episode_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    """The run refuses a damaged demo file with one line naming it (exit 2) and leaves every file as it was."""
    from h2r_eval.cli import main
    from h2r_eval.data import DemoFileError

    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    argv = ["--encoder", "oracle-state", "--suite", "pusht", "--policy", "bc", "--preset", "smoke",
            "--results", str(tmp_path / "results"), "--no-progress"]
    assert main(argv) == 0
    [episode] = sorted((tmp_path / "home" / "demos").rglob("episode_000001.npz"))
    data = episode.read_bytes()
    episode.write_bytes(data[: len(data) // 2])
    others = {p: p.read_bytes() for p in (tmp_path / "home").rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main([*argv, "--seeds", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(episode) in err and "does not match its index" in err
    assert {p: p.read_bytes() for p in (tmp_path / "home").rglob("*") if p.is_file()} == others
    # unreadable without an index entry to compare with (a file a kill left behind, say)
    with pytest.raises(DemoFileError, match="is not readable .*delete it and rerun"):
        Episode.from_file(episode)
    # the advice works: delete it and rerun -- the seed is recorded again, the same file as before
    episode.unlink()
    assert main([*argv, "--seeds", "1"]) == 0
    assert episode.read_bytes() == data


def test_a_garbled_demo_index_is_rebuilt_from_the_files_or_named(store, tmp_path):
    from h2r_eval.data import DemoFileError, DemoSet

    demo_set, _ = store.record(ENV, [0, 1], cameras=("corner2",), image_size=44, progress=False)
    index_path, shas = demo_set.directory / "index.json", {s: demo_set.index[s]["sha256"] for s in ("0", "1")}
    for garbled in (index_path.read_text()[:100], "[]", '{"0": 3}'):
        index_path.write_text(garbled)
        with pytest.raises(DemoFileError, match=f"demo index {index_path} is not readable.*rerun the command"):
            DemoSet.from_directory(demo_set.directory)
        again, steps = store.record(ENV, [0, 1], cameras=("corner2",), image_size=44, progress=False)
        assert steps == 0 and {s: again.index[s]["sha256"] for s in ("0", "1")} == shas, garbled


def test_a_demo_file_cut_short_without_its_index_entry_is_recorded_again(store):
    demo_set, _ = store.record(ENV, [0], cameras=("corner2",), image_size=36, progress=False)
    path, data = demo_set.episode_path(0), demo_set.episode_path(0).read_bytes()
    (demo_set.directory / "index.json").unlink()
    path.write_bytes(data[:1000])  # a kill mid-write that left a partial file where the episode goes
    _again, steps = store.record(ENV, [0], cameras=("corner2",), image_size=36, progress=False)
    assert steps > 0 and path.read_bytes() == data


class _Executed(gym.Wrapper):
    """Keeps the actions the env was stepped with."""

    def __init__(self, env):
        super().__init__(env)
        self.executed = []

    def step(self, action):
        self.executed.append(np.array(action))
        return self.env.step(action)


def test_noisy_demos_run_perturbed_actions_and_keep_the_experts_labels(store):
    """``action_noise``: the env runs label + seeded Gaussian noise (clipped), the episode keeps the labels."""
    from h2r_envs.experts.base import NOISE_STREAM

    env = _Executed(gym.make(ENV, cameras=("corner2",), image_size=40))
    noisy = record_episode(env, experts.make(ENV), 1, action_noise=0.2)
    executed, env.executed = np.stack(env.executed), []
    again = record_episode(env, experts.make(ENV), 1, action_noise=0.2)
    clean = record_episode(env, experts.make(ENV), 1)
    env.close()
    noise = np.random.default_rng([1, NOISE_STREAM]).normal(0.0, 0.2, executed.shape)
    np.testing.assert_allclose(executed, np.clip(noisy.actions + noise, -1, 1), atol=1e-6)
    assert np.abs(executed - noisy.actions).mean() > 0.05  # the env ran other actions than the labels
    for key, value in noisy.arrays().items():  # seeded: the same episode twice
        np.testing.assert_array_equal(again.arrays()[key], value, err_msg=key)
    n = min(len(noisy), len(clean))
    assert not np.allclose(noisy.state[:n], clean.state[:n])  # it visited other states

    with pytest.raises(ValueError, match="action_noise must be >= 0"):
        next(iter(experts.run_expert(env, experts.make(ENV), 0, action_noise=-0.1)))

    plain, _ = store.record(ENV, [0], cameras=("corner2",), image_size=40, progress=False)
    perturbed, _ = store.record(ENV, [0], cameras=("corner2",), image_size=40, progress=False, action_noise=0.2)
    assert "action_noise" not in plain.meta and perturbed.meta["action_noise"] == 0.2  # plain keys unchanged
    assert perturbed.directory != plain.directory and perturbed.fingerprint != plain.fingerprint


def test_demos_that_do_not_start_where_the_env_resets_are_refused(tmp_path):
    """An entry recorded by other code (a changed state without a version bump) is named, not trained on."""
    from h2r_eval.data import DemoFileError

    store = DemoStore(tmp_path)
    demos, _ = store.record(ENV, [0, 1], cameras=("corner2",), image_size=40, progress=False)
    again, steps = store.record(ENV, [0, 1], cameras=("corner2",), image_size=40, progress=False)
    assert steps == 0 and again.fingerprint == demos.fingerprint  # the check passes on honest demos
    ep = demos.episode(0)
    ep.state = ep.state.copy()
    ep.state[0, 2] += 0.01  # as if the state had been computed otherwise when it was recorded
    demos.write(0, ep)
    with pytest.raises(DemoFileError, match=r"first state of seed 0 is not what .* resets to now \(by up to 0\.01 in dims \[2\]\)"):
        store.record(ENV, [0, 1], cameras=("corner2",), image_size=40, progress=False)
