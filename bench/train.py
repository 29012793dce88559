"""Diffusion Policy training throughput: cached frozen features against pixels through the frozen encoder.

Both sides train lerobot's own ``DiffusionPolicy`` (n_obs_steps 2, horizon 16) with the same batch, on
the same PushT demo frames, with the same frozen encoder:

* ours: the harness's path -- the encoder's pooled features are computed once into the feature cache
  and DP reads them as ``observation.environment_state`` (``h2r_eval.policies.chunked``);
* peer: the usual way -- DP takes ``observation.images.top`` and its ``rgb_encoder`` is the frozen
  encoder (no gradients, eval mode), so every training step encodes ``batch x n_obs_steps`` frames.

Steps alternate between the two in blocks, 3 repeats; the median steps/s is reported. The one-off cost
of filling the cache is printed too (and what it adds per epoch). Target: >= 5x with ViT-B/16.

    python bench/train.py [--batch 64] [--encoders random-vit-b16:224,random-vit-tiny:112]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


class FrozenRgbEncoder(nn.Module):
    """DP's ``rgb_encoder`` replaced by a frozen encoder: lerobot images -> pooled ``(B, D)``."""

    def __init__(self, encoder):
        super().__init__()
        self.encoder = encoder
        self.feature_dim = encoder.dim

    def forward(self, x):
        with torch.no_grad():
            return self.encoder._features(self.encoder.preprocess_float(x))


def _timed_steps(policy, opt, batches) -> float:
    t0 = time.perf_counter()
    for batch in batches:
        loss, _ = policy.forward(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return len(batches) / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--encoders", default="random-vit-b16:224,random-vit-tiny:112",
                    help="name:input_size, comma-separated")
    ap.add_argument("--demos", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(len(os.sched_getaffinity(0)))

    import encoders
    from h2r_eval.data import DemoStore
    from h2r_eval.features import FeatureCache
    from h2r_eval.policies.chunked import input_features, instantiate, lerobot_config
    from h2r_eval.policies.dp import DPConfig
    from h2r_eval.policies.sample_windows import TrainingFrames, demo_norms

    env_id, cam, size = "h2r/PushT-PushT-v0", "top", 96
    with tempfile.TemporaryDirectory() as tmp:
        demos, _ = DemoStore(Path(tmp) / "demos").record(env_id, list(range(args.demos)), cameras=(cam,),
                                                         image_size=size, progress=False)
        eps = [demos.episode(s) for s in demos.successful_seeds()]
        frames = sum(len(e.actions) for e in eps)
        cfg = DPConfig(batch_size=args.batch)
        print(f"DP training steps/s, batch {args.batch}, PushT {len(eps)} demos ({frames} frames, {size}px), "
              f"n_obs_steps {cfg.obs_steps}; median of {args.repeats} alternating repeats")
        print(f"{'encoder':28s} {'ours (cached)':>14s} {'peer (pixels)':>14s} {'ratio':>8s}  cache fill (one-off)")
        for item in args.encoders.split(","):
            name, input_size = item.split(":")
            enc = encoders.make(name, input_size=int(input_size))
            cache = FeatureCache(Path(tmp) / "features" / name)
            t0 = time.perf_counter()
            feat_eps = cache.demo_features(enc, demos, (cam,), demos.successful_seeds(), progress=False)
            fill_s = time.perf_counter() - t0
            pix_eps = [{"pixels": {cam: e.pixels[cam]}, "agent_pos": e.agent_pos, "actions": e.actions} for e in eps]

            # ours: DP on cached features
            ours_data = TrainingFrames(feat_eps, cfg, demo_norms(feat_eps))
            torch.manual_seed(0)
            ours = instantiate(cfg, lerobot_config(cfg, input_features(
                cfg, state_dim=2, cameras=(cam,), feat_dim=enc.dim), 2))
            # peer: the same DP on pixels, the frozen encoder as its rgb_encoder
            peer_cfg = DPConfig(batch_size=args.batch, mode="finetune")
            peer_data = TrainingFrames(pix_eps, peer_cfg, demo_norms(pix_eps))
            torch.manual_seed(0)
            peer = instantiate(cfg, lerobot_config(peer_cfg, input_features(
                peer_cfg, state_dim=2, cameras=(cam,), image_size=size), 2, enc.dim))
            peer.diffusion.rgb_encoder = FrozenRgbEncoder(enc)
            assert sum(p.numel() for p in ours.parameters()) == sum(p.numel() for p in peer.parameters() if p.requires_grad)
            opts = [torch.optim.AdamW([p for p in m.parameters() if p.requires_grad], lr=1e-4) for m in (ours, peer)]
            ours.train(), peer.train()
            gen = torch.Generator().manual_seed(0)
            heavy = enc.dim >= 512
            n_ours, n_peer = (10, 2) if heavy else (20, 6)
            r_ours, r_peer = [], []
            for rep in range(args.repeats):
                idx = [torch.randint(0, len(ours_data), (args.batch,), generator=gen) for _ in range(n_ours + n_peer)]
                b_ours = [ours_data.batch(i) for i in idx[:n_ours]]
                b_peer = [peer_data.batch(i) for i in idx[n_ours:]]
                if rep == 0:  # warm-up
                    _timed_steps(ours, opts[0], b_ours[:2])
                    _timed_steps(peer, opts[1], b_peer[:1])
                order = [(ours, opts[0], b_ours, r_ours), (peer, opts[1], b_peer, r_peer)]
                for pol, opt, batches, out in (order if rep % 2 == 0 else order[::-1]):
                    out.append(_timed_steps(pol, opt, batches))
            so, sp = statistics.median(r_ours), statistics.median(r_peer)
            steps_per_epoch = -(-len(ours_data) // args.batch)
            print(f"{name + f' @ {input_size}px':28s} {so:14.2f} {sp:14.3f} {so / sp:7.1f}x  {fill_s:.1f} s "
                  f"(= {fill_s / steps_per_epoch:.2f} s/step over one {steps_per_epoch}-step epoch)", flush=True)


if __name__ == "__main__":
    main()
