"""The feature cache: same inputs, no re-encoding; keys separate encoders and views."""

from __future__ import annotations

import numpy as np
import pytest

import encoders
from h2r_eval.data import DemoStore
from h2r_eval.features import FeatureCache

ENV = "h2r/CortexBench-Hammer-v0"


@pytest.fixture(scope="module")
def demo_set(tmp_path_factory):
    ds, _ = DemoStore(tmp_path_factory.mktemp("demos")).record(ENV, [0], cameras=("corner2",), image_size=32, progress=False)
    return ds


def test_second_run_encodes_nothing(demo_set, tmp_path):
    enc = encoders.make("random-vit-tiny", input_size=32)
    cache = FeatureCache(tmp_path)
    first = cache.demo_features(enc, demo_set, ("corner2",), [0], progress=False)
    n = len(demo_set.episode(0))
    assert cache.frames_encoded == n
    second_cache = FeatureCache(tmp_path)
    second = second_cache.demo_features(enc, demo_set, ("corner2",), [0], progress=False)
    assert second_cache.frames_encoded == 0
    np.testing.assert_array_equal(first[0]["features"], second[0]["features"])
    assert first[0]["features"].shape == (n, enc.dim)
    # the cached features are the encoder's output on the stored frames
    direct = enc.encode(demo_set.episode(0).pixels["corner2"][:5]).numpy()
    np.testing.assert_allclose(first[0]["features"][:5], direct, rtol=1e-5, atol=1e-5)
    # a cached episode is read memory-mapped, read-only
    cached = second_cache.episode_features(enc, demo_set.episode(0), "corner2", 32)
    assert isinstance(cached, np.memmap) and not cached.flags.writeable
    np.testing.assert_array_equal(cached, first[0]["features"])


def test_keys_separate_encoders_and_outputs(demo_set, tmp_path):
    cache = FeatureCache(tmp_path)
    ep = demo_set.episode(0)
    a = encoders.make("random-vit-tiny", input_size=32)
    b = encoders.make("random-vit-tiny", input_size=48)
    assert a.fingerprint != b.fingerprint
    assert cache.path(a, ep, "corner2", 32) != cache.path(b, ep, "corner2", 32)
    assert cache.path(a, ep, "corner2", 32) != cache.path(a, ep, "corner2", 32, output="tokens")
    tokens = cache.episode_features(a, ep, "corner2", 32, output="tokens")
    assert tokens.shape == (len(ep), 4, a.dim)


def test_oracle_features_are_the_state(demo_set, tmp_path):
    cache = FeatureCache(tmp_path)
    out = cache.demo_features(encoders.make("oracle-state"), demo_set, ("corner2",), [0], progress=False)
    np.testing.assert_array_equal(out[0]["features"], demo_set.episode(0).state)


def test_several_cameras_are_concatenated(tmp_path):
    ds, _ = DemoStore(tmp_path / "demos").record(ENV, [0], cameras=("corner2", "gripperPOV"), image_size=32,
                                                 progress=False)
    enc = encoders.make("random-vit-tiny", input_size=32)
    cache = FeatureCache(tmp_path / "features")
    both = cache.demo_features(enc, ds, ("corner2", "gripperPOV"), [0], progress=False)[0]["features"]
    one = cache.demo_features(enc, ds, ("gripperPOV",), [0], progress=False)[0]["features"]
    assert both.shape[1] == 2 * enc.dim
    np.testing.assert_array_equal(both[:, enc.dim :], one)


@pytest.mark.parametrize("damage", ["truncated", "random bytes", "wrong shape", "zeros of the right shape"])
def test_a_damaged_cached_file_is_named_and_encoded_again(demo_set, tmp_path, capsys, damage):
    enc = encoders.make("random-vit-tiny", input_size=32)
    ep = demo_set.episode(0)
    cache = FeatureCache(tmp_path)
    genuine = np.array(cache.episode_features(enc, ep, "corner2", 32))
    path = cache.path(enc, ep, "corner2", 32)
    assert path.with_suffix(".sha256").read_text().strip()
    data = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "random bytes":
        path.write_bytes(np.random.default_rng(0).integers(0, 256, len(data), dtype=np.uint8).tobytes())
    elif damage == "wrong shape":
        np.save(path, genuine[:-3])
    else:
        np.save(path, np.zeros_like(genuine))
    capsys.readouterr()
    again = FeatureCache(tmp_path)
    got = again.episode_features(enc, ep, "corner2", 32)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"cached features {path} are damaged" in err[0] and "encoding them again" in err[0]
    assert again.frames_encoded == len(ep)
    np.testing.assert_array_equal(got, genuine)
    # healed: the next load is a hit again, silent
    third = FeatureCache(tmp_path)
    np.testing.assert_array_equal(third.episode_features(enc, ep, "corner2", 32), genuine)
    assert third.frames_encoded == 0 and capsys.readouterr().err == ""


def test_a_file_cached_before_sidecars_is_adopted_without_encoding(demo_set, tmp_path, capsys):
    enc = encoders.make("random-vit-tiny", input_size=32)
    ep = demo_set.episode(0)
    FeatureCache(tmp_path).episode_features(enc, ep, "corner2", 32)
    sidecar = FeatureCache(tmp_path).path(enc, ep, "corner2", 32).with_suffix(".sha256")
    recorded = sidecar.read_text()
    sidecar.unlink()
    cache = FeatureCache(tmp_path)
    cache.episode_features(enc, ep, "corner2", 32)
    assert cache.frames_encoded == 0 and sidecar.read_text() == recorded and capsys.readouterr().err == ""
