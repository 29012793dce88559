"""Which floating-point operations of a cell give other bits on another CPU, op by op.

Every operation a BC cell and MAE pre-training run on the CPU -- the encoder's pieces (patch-embedding
convolution, the Linear layers' matrix products, LayerNorm, softmax attention, GELU), a whole
random-init ViT-tiny forward, BC's BatchNorm-MLP training steps (forward, backward, Adam) and one MAE
pre-training step -- is run on inputs made the same way everywhere (NumPy's seeded generator, float64
cast to float32), and its output is hashed. ``--save FILE`` writes the hashes with the machine they were
made on; ``--compare FILE`` runs them here and names each operation whose bits differ from that file's,
with the largest difference. ``--variants`` runs them again in fresh processes with the choices another
CPU makes differently forced here (torch's kernel set, oneDNN's ISA, MKL's code branch, the thread
count), which shows which knob reaches which operation.

    python scripts/numerics_ops.py --save numerics.json
    python scripts/numerics_ops.py --compare scripts/data/numerics-amd-epyc-native.json
    python scripts/numerics_ops.py --variants
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

#: (label, environment variables, torch threads); the first is this machine as ``h2r-eval`` runs it.
VARIANTS = [
    ("this machine", {}, None),
    ("torch kernels AVX2 + oneDNN AVX2", {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2"}, None),
    ("torch scalar kernels", {"ATEN_CPU_CAPABILITY": "default"}, None),
    ("oneDNN SSE4.1", {"ONEDNN_MAX_CPU_ISA": "SSE41"}, None),
    ("MKL branch COMPATIBLE", {"MKL_CBWR": "COMPATIBLE"}, None),
    ("portable numerics", {"H2R_NUMERICS": "portable"}, None),
    ("1 torch thread", {}, 1),
]


def _inputs(seed: int, *shape: int):
    import numpy as np
    import torch

    return torch.from_numpy(np.random.default_rng(seed).standard_normal(shape).astype(np.float32))


def _frames(seed: int, *shape: int):
    """uint8 frames ``N x H x W x 3`` made the same way everywhere."""
    return (_inputs(seed, *shape).numpy() * 40 + 128).clip(0, 255).astype("uint8")


def _train_bc(in_dim: int, batch: int, steps: int, seeds: tuple[int, int]):
    """A BatchNorm-MLP trained ``steps`` Adam steps (MSE) on one batch, as ``train_bc`` makes them: the
    network and its losses."""
    import torch
    from torch import nn

    from h2r_eval.policies.bc import BCPolicy

    torch.manual_seed(0)
    net = BCPolicy(in_dim, 4)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    x, y = _inputs(seeds[0], batch, in_dim), _inputs(seeds[1], batch, 4).tanh()
    losses = []
    for _ in range(steps):
        loss = nn.functional.mse_loss(net(x), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.detach())
    return net, losses


def operations() -> dict[str, object]:
    """name -> zero-argument function returning the tensors to hash."""
    import torch

    def linear():  # the ViT's qkv projection and BC's hidden layers: MKL's sgemm
        x, w, b = _inputs(1, 197 * 8, 192), _inputs(2, 576, 192), _inputs(3, 576)
        return [torch.nn.functional.linear(x, w, b)]

    def matmul_small():  # BC's 256-wide layers at batch 256
        return [_inputs(4, 256, 579) @ _inputs(5, 579, 256)]

    def conv_patch_embed():  # ViT-tiny's 16x16 stride-16 patch embedding: oneDNN
        return [torch.nn.functional.conv2d(_inputs(6, 8, 3, 224, 224), _inputs(7, 192, 3, 16, 16) * 0.02, stride=16)]

    def layer_norm():
        return [torch.nn.functional.layer_norm(_inputs(8, 8, 197, 192), (192,))]

    def softmax_attention():
        q, k, v = (_inputs(s, 8, 3, 197, 64) for s in (9, 10, 11))
        return [torch.nn.functional.scaled_dot_product_attention(q, k, v)]

    def gelu():
        return [torch.nn.functional.gelu(_inputs(12, 8, 197, 768))]

    def exp_tanh():
        x = _inputs(13, 1 << 16)
        return [torch.exp(x), torch.tanh(x)]

    def sum_reduction():
        return [_inputs(14, 1 << 20).sum(), _inputs(15, 512, 2048).sum(dim=0)]

    def vit_tiny_forward():  # random-vit-tiny's features of four frames: preprocessing and the whole ViT
        from encoders.builtin import make_random

        frames = _frames(16, 4, 224, 224, 3)
        with torch.no_grad():
            return [make_random("random-vit-tiny").encode(frames)]

    def bc_train_steps():  # BatchNorm-MLP, MSE, Adam: 20 steps, as train_bc makes them
        net, losses = _train_bc(579, 256, 20, (17, 18))
        return [torch.stack(losses), *[p.detach() for p in net.parameters()]]

    def mae_step():  # one MAE pre-training step of sim-mae-tiny's architecture (ViT-tiny, 112 px)
        from encoders.architectures import build_network
        from encoders.pretrain.mae import MaskedAutoencoder
        from encoders.pretrain.presets import get_pretrain_preset

        preset = get_pretrain_preset("mae", "sim-mae-tiny")
        torch.manual_seed(0)
        encoder, _, _ = build_network(preset.architecture, {**preset.arch_kwargs, "img_size": preset.image_size})
        model = MaskedAutoencoder(encoder, decoder_dim=preset.decoder_dim, decoder_depth=preset.decoder_depth,
                                  decoder_heads=preset.decoder_heads, norm_pix_loss=preset.norm_pix_loss)
        opt = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-4)
        imgs = _inputs(19, 4, 3, preset.image_size, preset.image_size)
        loss = model(imgs, generator=torch.Generator().manual_seed(0))[0]
        opt.zero_grad()
        loss.backward()
        opt.step()
        return [loss.detach(), *[p.detach() for p in model.parameters()]]

    def vit_tiny_odd_batches():  # the feature cache encodes an episode at a time: batches of other sizes
        from encoders.builtin import make_random

        encoder = make_random("random-vit-tiny")
        frames, small = _frames(20, 35, 224, 224, 3), _frames(21, 3, 96, 96, 3)  # small: resized to 224
        with torch.no_grad():
            return [encoder.encode(frames[:32]), encoder.encode(frames[32:]), encoder.encode(small)]

    def bc_small_batches():  # an epoch's last, short batch in training; the rollout's batches of 1 and 8
        net, losses = _train_bc(203, 5, 5, (22, 23))
        net.eval()
        with torch.no_grad():
            return [losses[-1], net(_inputs(24, 1, 203)), net(_inputs(25, 8, 203)),
                    *[p.detach() for p in net.parameters()]]

    return {f.__name__: f for f in (linear, matmul_small, conv_patch_embed, layer_norm, softmax_attention, gelu,
                                    exp_tanh, sum_reduction, vit_tiny_forward, bc_train_steps, mae_step,
                                    vit_tiny_odd_batches, bc_small_batches)}


def measure() -> dict[str, object]:
    from h2r_eval import numerics

    numerics.select(None)  # $H2R_NUMERICS, before torch is imported
    import numpy as np
    import torch

    from h2r_eval.results import machine

    threads = os.environ.get("H2R_TORCH_THREADS")
    torch.set_num_threads(int(threads) if threads else len(os.sched_getaffinity(0)))
    torch.use_deterministic_algorithms(True, warn_only=True)
    numerics.apply()
    out: dict[str, object] = {"machine": machine(), "ops": {}}
    for name, fn in operations().items():
        tensors = [t.detach().cpu().numpy() if hasattr(t, "detach") else np.asarray(t) for t in fn()]
        if not tensors:
            continue
        digest = hashlib.sha256(b"".join(np.ascontiguousarray(t, dtype=np.float32).tobytes() for t in tensors))
        flat = np.concatenate([np.ravel(t).astype(np.float64) for t in tensors])
        out["ops"][name] = {"sha256": digest.hexdigest()[:16], "sample": flat[:: max(1, flat.size // 64)][:64].tolist(),
                            "scale": float(np.abs(flat).max())}
    out["torch"] = torch.__version__
    return out


def compare(ref: dict, got: dict) -> list[str]:
    import numpy as np

    lines = []
    for name, r in ref["ops"].items():
        g = got["ops"].get(name)
        if g is None:
            lines.append(f"{name:20s} not run here")
        elif g["sha256"] == r["sha256"]:
            lines.append(f"{name:20s} identical")
        else:
            diff = float(np.max(np.abs(np.array(g["sample"]) - np.array(r["sample"]))))
            lines.append(f"{name:20s} differs (max |diff| on a sample {diff:.2e}, values up to {r['scale']:.2e})")
    lines += [f"{name:20s} not in the reference file" for name in got["ops"] if name not in ref["ops"]]
    return lines


def _label(m: dict) -> str:
    return (f"{m['cpu_model']}, torch kernels {m['torch_cpu_capability']}, {m['torch_threads']} threads, "
            f"numerics {m.get('numerics', 'native')}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--save", type=Path, help="write this machine's hashes to FILE")
    ap.add_argument("--compare", type=Path, help="name the operations whose bits differ from FILE's")
    ap.add_argument("--variants", action="store_true", help="which knob reaches which operation, on this machine")
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.json:
        print(json.dumps(measure()))
        return
    if args.variants:
        results = []
        for label, env, threads in VARIANTS:
            extra = {"H2R_TORCH_THREADS": str(threads)} if threads else {}
            proc = subprocess.run([sys.executable, __file__, "--json"], capture_output=True, text=True,
                                  env={**os.environ, **env, **extra})
            if proc.returncode != 0:
                sys.exit(f"{label}: failed\n{proc.stderr[-2000:]}")
            results.append((label, json.loads(proc.stdout.strip().splitlines()[-1])))
        ref = results[0][1]
        names = list(ref["ops"])
        print(f"reference: {_label(ref['machine'])}")
        print(f"{'variant':34s} " + " ".join(f"{n[:12]:>12s}" for n in names))
        for label, got in results:
            cells = ["same" if got["ops"][n]["sha256"] == ref["ops"][n]["sha256"] else "DIFFERS" for n in names]
            print(f"{label:34s} " + " ".join(f"{c:>12s}" for c in cells))
        return
    got = measure()
    print(f"this machine: {_label(got['machine'])}")
    if args.save:
        args.save.write_text(json.dumps(got, indent=1) + "\n")
        print(f"wrote {args.save}")
    if args.compare:
        ref = json.loads(args.compare.read_text())
        print(f"against:      {_label(ref['machine'])} (torch {ref['torch']})")
        print("\n".join(compare(ref, got)))


if __name__ == "__main__":
    main()
