"""Every checkpoint format: a file written in the upstream layout loads through ``encoders.make`` and
gives the same features as the reference model built directly from timm / torchvision /
transformers with ``load_state_dict(strict=True)``; broken files fail with the keys listed."""

from __future__ import annotations

import argparse
import json
import os
import pickle
from pathlib import Path

import numpy as np
import pytest
import timm
import torch
import torchvision

import encoders
from encoders.checkpoints import CheckpointError, UnsafeCheckpointError
from tests.encoders.checkpoint_layouts import HF_VIT, LAYOUTS, VIT_ENCODER, expand

SMALL = {"D": 64, "L": 2, "P": 16, "N": 4, "Dd": 32, "Ld": 1, "H": 16, "T": 24}
SMALL_HEADS = 2
SMALL_SIZE = 32


def _rand(shape, gen):
    return torch.randn(shape, generator=gen) * 0.05


def _tensors(template, dims, gen):
    return {k: _rand(s, gen) for k, s in expand(template, dims).items()}


def _write_card(tmp_path: Path, name: str, **fields) -> Path:
    lines = [f'name = "{name}"', 'description = "test card"', f'weights_file = "{name}.pth"', 'source = "test"']
    arch_kwargs = fields.pop("arch_kwargs", {})
    for k, v in fields.items():
        lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    if arch_kwargs:
        lines.append("[arch_kwargs]")
        lines += [f"{k} = {v!r}" for k, v in arch_kwargs.items()]
    path = tmp_path / f"{name}.toml"
    path.write_text("\n".join(lines).replace("(", "[").replace(")", "]") + "\n")
    return path


def _vit_card(tmp_path, fmt, size=SMALL_SIZE, dims=SMALL, heads=SMALL_HEADS, **extra):
    kwargs = {"img_size": size, "embed_dim": dims["D"], "depth": dims["L"], "num_heads": heads, "patch_size": dims["P"]}
    return _write_card(tmp_path, f"test-{fmt}", architecture="timm:vit_base_patch16_224", format=fmt, input_size=size,
                       arch_kwargs={**kwargs, **extra.pop("arch_kwargs", {})}, **extra)


def _timm_reference(dims, heads, size, encoder_sd, **kwargs):
    ref = timm.create_model("vit_base_patch16_224", pretrained=False, num_classes=0, img_size=size,
                            embed_dim=dims["D"], depth=dims["L"], num_heads=heads, patch_size=dims["P"], **kwargs)
    ref.load_state_dict(encoder_sd, strict=True)
    return ref.eval()


def _images(n, size, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, size, size, 3), dtype=np.uint8)


def _imagenet(x_uint8, mean=(0.485, 0.456, 0.406), std=(0.229, 0.224, 0.225)):
    x = torch.from_numpy(x_uint8).permute(0, 3, 1, 2).float() / 255
    return torchvision.transforms.Normalize(mean, std)(x)


def _mae_args():
    return argparse.Namespace(batch_size=64, epochs=800, accum_iter=1, model="mae_vit_base_patch16", input_size=224,
                              mask_ratio=0.75, norm_pix_loss=True, weight_decay=0.05, lr=None, blr=1.5e-4,
                              min_lr=0.0, warmup_epochs=40, data_path="/datasets01/imagenet_full_size/061417/",
                              output_dir="./output_dir", device="cuda", seed=0, resume="", start_epoch=0,
                              num_workers=10, pin_mem=True, world_size=8, local_rank=-1, dist_on_itp=False,
                              dist_url="env://", distributed=True)


def _mae_file(tmp_path, layout, dims, gen, name="ckpt.pth"):
    spec = LAYOUTS[layout]
    model = {}
    for template in spec["model"]:
        model.update(_tensors(template, dims, gen))
    ckpt = {"model": model}
    if "optimizer" in spec["top"]:
        ckpt.update(optimizer={"state": {}, "param_groups": [{"lr": 1.5e-4, "weight_decay": 0.05, "params": [0, 1]}]},
                    epoch=799, scaler={"scale": 65536.0, "growth_factor": 2.0, "backoff_factor": 0.5,
                                       "growth_interval": 2000, "_growth_tracker": 0},
                    args=_mae_args())
    assert tuple(ckpt) == spec["top"]
    path = tmp_path / name
    torch.save(ckpt, path)
    return path, {k: v for k, v in model.items() if k in expand(VIT_ENCODER, dims)}


@pytest.mark.parametrize("layout", ["mae-pretrain", "mae-encoder", "mvp", "vc1"])
def test_vit_layouts_match_timm(tmp_path, layout):
    fmt = {"mae-pretrain": "mae", "mae-encoder": "mae"}.get(layout, layout)
    gen = torch.Generator().manual_seed(1)
    path, encoder_sd = _mae_file(tmp_path, layout, SMALL, gen)
    enc = encoders.make(str(_vit_card(tmp_path, fmt)), checkpoint=path)
    ref = _timm_reference(SMALL, SMALL_HEADS, SMALL_SIZE, encoder_sd)
    imgs = _images(3, SMALL_SIZE)
    with torch.inference_mode():
        expected = ref.forward_features(_imagenet(imgs))
    torch.testing.assert_close(enc.encode(imgs), expected[:, 0], rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(enc.tokens(imgs), expected[:, 1:], rtol=1e-5, atol=1e-5)


def test_mae_pretrain_checkpoint_at_vit_b(tmp_path):
    dims = {"D": 768, "L": 12, "P": 16, "N": 196, "Dd": 512, "Ld": 8}
    gen = torch.Generator().manual_seed(2)
    path, encoder_sd = _mae_file(tmp_path, "mae-pretrain", dims, gen)
    enc = encoders.make("mae-h2r", checkpoint=path)  # the paper card itself
    ref = _timm_reference(dims, 12, 224, encoder_sd)
    imgs = _images(1, 224)
    with torch.inference_mode():
        expected = ref.forward_features(_imagenet(imgs))[:, 0]
    torch.testing.assert_close(enc.encode(imgs), expected, rtol=1e-4, atol=1e-4)
    assert enc.dim == 768


def _r3m_file(tmp_path, layout, convnet_sd, dims, gen):
    spec = LAYOUTS[layout]
    sd = {spec["prefix"] + "convnet." + k: v for k, v in convnet_sd.items()}
    sd.update({spec["prefix"] + k: v for k, v in _tensors(spec["lang"], dims, gen).items()})
    ckpt = {"r3m": sd}
    if "global_step" in spec["top"]:
        ckpt["global_step"] = 20000
    assert tuple(ckpt) == spec["top"]
    path = tmp_path / "model.pt"
    torch.save(ckpt, path)
    return path


def _r3m_preprocess(imgs, mean, std):
    """R3M.forward: [0,255] -> /255 -> Resize(256) + CenterCrop(224) unless already 224 -> Normalize."""
    x = torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255.0
    t = torchvision.transforms
    if tuple(x.shape[1:]) != (3, 224, 224):
        x = t.CenterCrop(224)(t.Resize(256, antialias=True)(x))
    return t.Normalize(mean, std)(x)


@pytest.mark.parametrize("layout,arch", [("r3m-resnet", "resnet18"), ("r3m-snapshot-resnet", "resnet50")])
def test_r3m_resnet_matches_torchvision(tmp_path, layout, arch):
    gen = torch.Generator().manual_seed(3)
    ref = getattr(torchvision.models, arch)(weights=None)
    ref.fc = torch.nn.Identity()
    convnet_sd = {k: (_rand(v.shape, gen) if v.is_floating_point() else v) for k, v in ref.state_dict().items()}
    for k, v in convnet_sd.items():  # keep BatchNorm statistics sane
        if k.endswith("running_var"):
            convnet_sd[k] = v.abs() + 1.0
    ref.load_state_dict(convnet_sd, strict=True)
    ref.eval()
    dims = {**SMALL, "E": 512 if arch == "resnet18" else 2048, "H": 8}
    path = _r3m_file(tmp_path, layout, convnet_sd, dims, gen)
    card = _write_card(tmp_path, "test-r3m", architecture=f"torchvision:{arch}", format="r3m", convnet="resnet",
                       input_size=224, resize=256, pooling="avg")
    enc = encoders.make(str(card), checkpoint=path)
    imgs = _images(2, 160)  # not 224: R3M resizes to 256 and centre-crops 224
    with torch.inference_mode():
        expected = ref(_r3m_preprocess(imgs, (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)))
    torch.testing.assert_close(enc.encode(imgs), expected, rtol=1e-4, atol=1e-4)
    imgs224 = _images(1, 224, seed=5)  # already 224: normalisation only, as R3M
    with torch.inference_mode():
        expected = ref(_r3m_preprocess(imgs224, (0.485, 0.456, 0.406), (0.229, 0.224, 0.225)))
    torch.testing.assert_close(enc.encode(imgs224), expected, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("size", ["small", "vit-b"])
def test_r3m_vit_matches_huggingface(tmp_path, size):
    from transformers import ViTConfig, ViTModel

    dims = {**SMALL, "E": 64} if size == "small" else {"D": 768, "L": 12, "P": 16, "N": 196, "H": 16, "T": 24, "E": 768}
    heads, img = (SMALL_HEADS, SMALL_SIZE) if size == "small" else (12, 224)
    gen = torch.Generator().manual_seed(4)
    convnet_sd = _tensors(HF_VIT, dims, gen)
    cfg = ViTConfig(hidden_size=dims["D"], num_hidden_layers=dims["L"], num_attention_heads=heads,
                    intermediate_size=4 * dims["D"], image_size=img, patch_size=dims["P"])
    ref = ViTModel(cfg, add_pooling_layer=True).eval()
    ref.load_state_dict(convnet_sd, strict=True)
    path = _r3m_file(tmp_path, "r3m-vit", convnet_sd, dims, gen)
    if size == "small":
        card = str(_vit_card(tmp_path, "r3m", convnet="hf-vit", resize=256, heads=heads,
                             mean=(0.5, 0.5, 0.5), std=(0.5, 0.5, 0.5), arch_kwargs={"norm_eps": 1e-12}))
    else:
        card = "r3m-h2r"  # the paper card itself
    enc = encoders.make(card, checkpoint=path)
    imgs = _images(2, img)
    with torch.inference_mode():
        x = torchvision.transforms.Normalize((0.5,) * 3, (0.5,) * 3)(torch.from_numpy(imgs).permute(0, 3, 1, 2).float() / 255)
        expected = ref(pixel_values=x).last_hidden_state[:, 0]
    torch.testing.assert_close(enc.encode(imgs), expected, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("suffix", [".pth", ".safetensors"])
def test_plain_timm_and_torchvision_state_dicts(tmp_path, suffix):
    from safetensors.torch import save_file

    gen = torch.Generator().manual_seed(6)
    vit = timm.create_model("vit_tiny_patch16_224", pretrained=False, num_classes=0, img_size=32)
    vit_sd = {k: _rand(v.shape, gen) for k, v in vit.state_dict().items()}
    vit.load_state_dict(vit_sd, strict=True)
    res = torchvision.models.resnet18(weights=None)
    res_sd = {k: (_rand(v.shape, gen) if v.is_floating_point() else v) for k, v in res.state_dict().items()}
    res_sd = {k: (v.abs() + 1 if k.endswith("running_var") else v) for k, v in res_sd.items()}
    res_sd = {k: v for k, v in res_sd.items() if not k.startswith("fc.")}
    res.fc = torch.nn.Identity()
    res.load_state_dict(res_sd, strict=True)
    for name, sd, arch, ref in (("timm", vit_sd, "timm:vit_tiny_patch16_224", vit), ("tv", res_sd, "torchvision:resnet18", res)):
        path = tmp_path / f"{name}{suffix}"
        if suffix == ".safetensors":
            save_file({k: v.contiguous() for k, v in sd.items()}, str(path))
        else:
            torch.save(sd, path)
        kwargs = {"arch_kwargs": {"img_size": 32}} if name == "timm" else {"pooling": "avg"}
        card = _write_card(tmp_path, f"test-{name}", architecture=arch, format="timm" if name == "timm" else "torchvision",
                           input_size=32, **kwargs)
        enc = encoders.make(str(card), checkpoint=path)
        imgs = _images(2, 32)
        with torch.inference_mode():
            out = ref.eval().forward_features(_imagenet(imgs))[:, 0] if name == "timm" else ref.eval()(_imagenet(imgs))
        torch.testing.assert_close(enc.encode(imgs), out, rtol=1e-5, atol=1e-5)


def test_renamed_or_missing_keys_are_listed(tmp_path):
    gen = torch.Generator().manual_seed(7)
    path, _ = _mae_file(tmp_path, "mae-encoder", SMALL, gen)
    ckpt = torch.load(path, weights_only=True)
    ckpt["model"]["blocks.0.attn.qkv.weightx"] = ckpt["model"].pop("blocks.0.attn.qkv.weight")
    del ckpt["model"]["norm.bias"]
    torch.save(ckpt, path)
    with pytest.raises(CheckpointError) as err:
        encoders.make(str(_vit_card(tmp_path, "mae")), checkpoint=path)
    msg = str(err.value)
    assert "missing keys ['blocks.0.attn.qkv.weight', 'norm.bias']" in msg
    assert "unexpected keys ['blocks.0.attn.qkv.weightx']" in msg


def test_wrong_architecture_is_an_error(tmp_path):
    gen = torch.Generator().manual_seed(8)
    path, _ = _mae_file(tmp_path, "mae-encoder", SMALL, gen)
    with pytest.raises(CheckpointError, match="shape mismatches"):
        encoders.make("mae-ssv2", checkpoint=path)  # ViT-B card, small file
    with pytest.raises(CheckpointError, match="no 'r3m' entry"):
        encoders.make("r3m-ssv2", checkpoint=path)


class _RunsCode:
    def __reduce__(self):
        return (os.system, ("touch pwned",))


def test_pickle_that_runs_code_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "evil.pth"
    with open(path, "wb") as f:
        pickle.dump({"model": _RunsCode()}, f)
    with pytest.raises(UnsafeCheckpointError, match="refused to unpickle"):
        encoders.make("mae-ssv2", checkpoint=path)
    assert not (tmp_path / "pwned").exists()


def test_missing_weights_name_the_path(tmp_path, monkeypatch):
    monkeypatch.setenv("H2R_HOME", str(tmp_path))
    with pytest.raises(CheckpointError) as err:
        encoders.make("mae-h2r")
    assert str(tmp_path / "weights" / "mae-h2r.pth") in str(err.value)
    monkeypatch.setenv("H2R_WEIGHTS", str(tmp_path / "elsewhere"))
    with pytest.raises(CheckpointError, match="elsewhere/vc1-vit-b.pth"):
        encoders.make("vc1-vit-b")


def test_sha256_recorded_then_enforced(tmp_path, monkeypatch):
    monkeypatch.setenv("H2R_HOME", str(tmp_path))
    gen = torch.Generator().manual_seed(9)
    path, _ = _mae_file(tmp_path, "mae-encoder", SMALL, gen)
    card = str(_vit_card(tmp_path, "mae"))
    with pytest.warns(UserWarning, match="no published sha256; recorded"):
        encoders.make(card, checkpoint=path)
    encoders.make(card, checkpoint=path)  # same file, no warning needed
    _mae_file(tmp_path, "mae-encoder", SMALL, torch.Generator().manual_seed(10))  # same path, new bytes
    with pytest.raises(CheckpointError, match="recorded at its first load"):
        encoders.make(card, checkpoint=path)
    pinned = _vit_card(tmp_path, "mae", sha256="0" * 64)
    with pytest.raises(CheckpointError, match="does not match the published"):
        encoders.make(str(pinned), checkpoint=path)


@pytest.mark.parametrize("layout,card", [("mae-encoder", "mae-ssv2"), ("mvp", "mvp-vit-b"), ("vc1", "vc1-vit-b")])
def test_vit_b_layouts_load_into_their_cards(tmp_path, layout, card):
    dims = {"D": 768, "L": 12, "P": 16, "N": 196, "Dd": 512, "Ld": 8}
    path, encoder_sd = _mae_file(tmp_path, layout, dims, torch.Generator().manual_seed(11))
    enc = encoders.make(card, checkpoint=path)
    ref = _timm_reference(dims, 12, 224, encoder_sd)
    imgs = _images(1, 224)
    with torch.inference_mode():
        expected = ref.forward_features(_imagenet(imgs))[:, 0]
    torch.testing.assert_close(enc.encode(imgs), expected, rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("suffix", [".pth", ".safetensors"])
def test_a_truncated_checkpoint_is_one_line_exit_2(tmp_path, suffix, capsys):
    """Half a weights file: the CLI names the file, says what is wrong in one line, exits 2."""
    from h2r_eval.cli import main

    gen = torch.Generator().manual_seed(9)
    path, _ = _mae_file(tmp_path, "mae-encoder", SMALL, gen)
    if suffix == ".safetensors":
        from safetensors.torch import save_file

        weights = {k: v.contiguous() for k, v in torch.load(path, weights_only=True)["model"].items()}
        path = tmp_path / "mae.safetensors"
        save_file(weights, path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=str(path)):
        encoders.make(str(_vit_card(tmp_path, "mae")), checkpoint=path)
    rc = main(["--encoder", "mae-ssv2", "--checkpoint", str(path), "--suite", "pusht",
               "--preset", "smoke", "--results", str(tmp_path / "results"), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err.count("\n") == 0 and str(path) in err and "not a readable" in err
    assert not (tmp_path / "results").exists()
    # the damaged file's sha256 was not recorded as the reference (the whole file would be refused)
    from encoders.checkpoints import sha256_registry_path

    registry = sha256_registry_path()
    assert not registry.exists() or str(path.resolve()) not in json.loads(registry.read_text())
    if suffix == ".pth":
        path.write_bytes(data)
        assert encoders.make(str(_vit_card(tmp_path, "mae")), checkpoint=path).dim > 0
