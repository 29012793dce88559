"""MAE and R3M pre-training on CPU: the loss falls, the output loads through encoders.make, and a
killed run resumes from its saved state. Demo-store episodes reach the trainer through the harness
(``h2r_eval.pretraining``); frame folders and video files through ``encoders.pretrain`` alone."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

import encoders
from encoders.pretrain.data import load_videos, read_labels
from encoders.pretrain.r3m import sample_five
from encoders.pretrain.text import HashedBagOfWords
from h2r_base.errors import ConfigError
from h2r_eval.cli import main
from h2r_eval.data import DemoStore
from h2r_eval.pretraining import pretrain


@pytest.fixture(scope="module")
def demo_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("demos")
    DemoStore(root).record("h2r/CortexBench-ButtonPress-v0", [0, 1, 2], cameras=("corner2",), image_size=32,
                           progress=False)
    return root


@pytest.mark.parametrize("method", ["mae", "r3m"])
def test_smoke_pretraining_learns_and_loads_back(method, demo_root, tmp_path, capsys):
    out = tmp_path / method
    assert main(["pretrain", "--method", method, "--preset", "smoke", "--data", str(demo_root), "--out", str(out),
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(f"[h2r-eval] pretrain {method} smoke on cpu: on {demo_root}\n") and "card" in printed
    report = json.loads((out / "report.json").read_text())
    assert report["steps"] == 30 and report["device"] == "cpu"
    first, last = report["loss_first"], report["loss_last_mean"]
    assert last < first, (first, last)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # our own output's sha256 was recorded when it was written
        enc = encoders.make(str(out / "card.toml"))
    frames = DemoStore(demo_root).record("h2r/CortexBench-ButtonPress-v0", [0], cameras=("corner2",), image_size=32,
                                         progress=False)[0].episode(0).pixels["corner2"][:4]
    feats = enc.encode(frames)
    assert feats.shape == (4, 192) and torch.isfinite(feats).all()
    assert enc.fingerprint != encoders.make("random-vit-tiny", input_size=32).fingerprint


def test_mae_resumes_where_it_stopped(demo_root, tmp_path, monkeypatch):
    from encoders.pretrain.train import Pretrainer

    out = tmp_path / "resume"
    save = Pretrainer._save_state

    def save_then_die(self):
        save(self)
        raise KeyboardInterrupt  # killed right after the first saved state (step 10)

    monkeypatch.setattr(Pretrainer, "_save_state", save_then_die)
    with pytest.raises(KeyboardInterrupt):
        pretrain("mae", "smoke", data=str(demo_root), out_dir=out, progress=False)
    assert torch.load(out / "train_state.pt", weights_only=True)["step"] == 10
    monkeypatch.setattr(Pretrainer, "_save_state", save)
    resumed = pretrain("mae", "smoke", data=str(demo_root), out_dir=out, progress=False)
    assert resumed["resumed_at_step"] == 10 and resumed["steps"] == 30
    straight = pretrain("mae", "smoke", data=str(demo_root), out_dir=tmp_path / "straight", progress=False)
    assert straight["resumed_at_step"] is None
    assert resumed["loss_last_mean"] == pytest.approx(straight["loss_last_mean"], rel=1e-5)
    from safetensors.torch import load_file

    a, b = load_file(str(out / "encoder.safetensors")), load_file(str(tmp_path / "straight" / "encoder.safetensors"))
    assert all(torch.allclose(a[k], b[k], atol=1e-6) for k in a), "an interrupted run ends where an uninterrupted one does"


def test_frame_folders_videos_and_ssv2_labels(tmp_path):
    import cv2

    (tmp_path / "74225").mkdir()
    for i in range(4):
        cv2.imwrite(str(tmp_path / "74225" / f"{i:05d}.jpg"), np.full((40, 60, 3), 40 * i, np.uint8))
    writer = cv2.VideoWriter(str(tmp_path / "116154.avi"), cv2.VideoWriter_fourcc(*"MJPG"), 10, (48, 48))
    for i in range(5):
        writer.write(np.full((48, 48, 3), 30 * i, np.uint8))
    writer.release()
    labels = tmp_path / "train.json"
    labels.write_text(json.dumps([{"id": "74225", "label": "pushing a cup from left to right",
                                   "template": "Pushing [something] from left to right", "placeholders": ["a cup"]}]))
    assert read_labels(labels) == {"74225": "pushing a cup from left to right"}
    videos = {v.id: v for v in load_videos(tmp_path, image_size=32, labels=labels)}
    assert videos["74225"].frames.shape == (4, 32, 32, 3) and videos["74225"].label.startswith("pushing")
    assert videos["116154"].frames.shape == (5, 32, 32, 3) and videos["116154"].label == ""
    with pytest.raises(ConfigError, match="no usable videos"):
        load_videos(tmp_path / "74225", image_size=32)


def test_r3m_sampling_and_text_fallback():
    vids, idx = sample_five(np.array([10, 50]), 64, np.random.default_rng(0))
    assert ((idx[:, 0] <= idx[:, 2]) & (idx[:, 2] < idx[:, 3]) & (idx[:, 3] < idx[:, 4]) & (idx[:, 4] <= idx[:, 1])).all()
    assert (idx[:, 1] < np.array([10, 50])[vids]).all()
    text = HashedBagOfWords()
    a, b, c = text(["push the block", "push the block", "open the drawer"])
    assert torch.equal(a, b) and not torch.equal(a, c) and a.shape == (768,)


def test_pretrain_errors():
    with pytest.raises(ConfigError, match="--data is required"):
        pretrain("mae", "smoke")
    from h2r_base.errors import UnknownNameError

    with pytest.raises(UnknownNameError, match="did you mean 'smoke'"):
        pretrain("mae", "smok")


def test_r3m_with_a_local_huggingface_text_encoder(demo_root, tmp_path):
    from transformers import DistilBertConfig, DistilBertModel, DistilBertTokenizer

    from encoders.pretrain.text import make_text_encoder

    folder = tmp_path / "tiny-distilbert"
    folder.mkdir()
    vocab = ["[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]", "press", "the", "button", "down", "from", "top"]
    (folder / "vocab.txt").write_text("\n".join(vocab) + "\n")
    DistilBertTokenizer(str(folder / "vocab.txt")).save_pretrained(folder)
    cfg = DistilBertConfig(vocab_size=len(vocab), dim=32, n_layers=1, n_heads=2, hidden_dim=64, max_position_embeddings=32)
    DistilBertModel(cfg).save_pretrained(folder)
    text = make_text_encoder(str(folder))
    emb = text(["press the button", "press the button down from the top"])
    assert emb.shape == (2, 32) and not torch.allclose(emb[0], emb[1])
    report = pretrain("r3m", "smoke", data=str(demo_root), out_dir=tmp_path / "out", text_encoder=str(folder),
                      progress=False, steps=5)
    assert report["text_encoder"] == f"hf:{folder}" and report["steps"] == 5
    with pytest.raises(ConfigError, match="not a local Hugging Face model folder"):
        make_text_encoder(str(tmp_path / "nothing-here"))
