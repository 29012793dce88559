"""The R3M objective (Nair et al. 2022), following facebookresearch/r3m ``trainer.py``.

Each sample is five frames of one video: the first and last of a random sub-clip (``s0``, ``g``)
and three ordered frames inside it (``s_a < s_b < s_c``). The loss is

* time-contrastive (``tcnweight``): ``s_b`` closer to ``s_c`` than ``s_a`` is, and ``s_a`` closer
  to ``s_b`` than to ``s_c``, against 3 shuffled negatives from other videos (negative L2 distance
  as similarity);
* video-language alignment (``langweight``): a 5-layer MLP scores ``(e(s0), e(s), text)``; later
  frames of the same video must score above earlier ones and above frames of other videos
  (3 negatives), masked for videos without a label;
* sparsity: ``l1weight * |e|_1 + l2weight * |e|_2``.

Defaults are R3M's (``cfgs/config_rep.yaml``): l1/l2 1e-5, tcn 1, lang 1, hidden 1024.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

EPS = 1e-8


class LanguageReward(nn.Module):
    """R3M's ``LanguageReward.pred``: ``[e0, e, l] -> score``."""

    def __init__(self, im_dim: int, text_dim: int, hidden: int = 1024):
        super().__init__()
        layers: list[nn.Module] = [nn.Linear(2 * im_dim + text_dim, hidden), nn.ReLU(inplace=True)]
        for _ in range(3):
            layers += [nn.Linear(hidden, hidden), nn.ReLU(inplace=True)]
        layers.append(nn.Linear(hidden, 1))
        self.pred = nn.Sequential(*layers)

    def forward(self, e0, e, lang):
        return self.pred(torch.cat([e0, e, lang], -1)).squeeze(-1)


def sample_five(lengths: np.ndarray, batch: int, rng: np.random.Generator, alpha: float = 0.2):
    """``(video index (B,), frame indices (B, 5))``: ``[start, end, a, b, c]``, ``start <= a < b < c <= end``."""
    vids = rng.integers(0, len(lengths), size=batch)
    out: np.ndarray = np.zeros((batch, 5), dtype=np.int64)
    for row, v in enumerate(vids):
        t = int(lengths[v])
        start = int(rng.integers(0, max(1, int(alpha * t)) + 1))
        end = int(rng.integers(min(t - 1, max(start + 2, int((1 - alpha) * t) - 1)), t))
        end = max(end, start + 2)
        a, b, c = sorted(rng.choice(np.arange(start, end + 1), size=3, replace=False))
        out[row] = (start, end, a, b, c)
    return vids, out


class R3MObjective(nn.Module):
    """Wraps a visual encoder ``(B, 3, H, W) -> (B, E)`` with R3M's language head and loss."""

    def __init__(self, encoder: nn.Module, im_dim: int, text_dim: int, *, hidden: int = 1024,
                 l1weight: float = 1e-5, l2weight: float = 1e-5, tcnweight: float = 1.0, langweight: float = 1.0):
        super().__init__()
        self.encoder = encoder
        self.lang_rew = LanguageReward(im_dim, text_dim, hidden)
        self.l1weight, self.l2weight, self.tcnweight, self.langweight = l1weight, l2weight, tcnweight, langweight

    @staticmethod
    def sim(a, b):
        return -torch.linalg.norm(a - b, dim=-1)

    def forward(self, frames: torch.Tensor, lang: torch.Tensor, has_label: torch.Tensor, generator=None):
        """Loss for ``frames`` ``(B, 5, 3, H, W)`` (normalised), ``lang`` ``(B, T)``, ``has_label`` ``(B,)``."""
        b = frames.shape[0]
        emb = self.encoder(frames.flatten(0, 1)).reshape(b, 5, -1)
        e0, eg, es0, es1, es2 = emb.unbind(1)
        metrics = {}
        loss = self.l2weight * torch.linalg.norm(emb, ord=2, dim=-1).mean()
        loss = loss + self.l1weight * torch.linalg.norm(emb, ord=1, dim=-1).mean()

        def perm():
            return torch.randperm(b, generator=generator)

        if self.tcnweight > 0:
            s02, s12, s01 = self.sim(es2, es0), self.sim(es2, es1), self.sim(es1, es0)
            neg0 = torch.stack([self.sim(es0, es0[perm()]) for _ in range(3)], -1)
            neg2 = torch.stack([self.sim(es2, es2[perm()]) for _ in range(3)], -1)
            t1 = -torch.log(EPS + torch.exp(s12) / (EPS + torch.exp(s02) + torch.exp(s12) + torch.exp(neg2).sum(-1)))
            t2 = -torch.log(EPS + torch.exp(s01) / (EPS + torch.exp(s01) + torch.exp(s02) + torch.exp(neg0).sum(-1)))
            tcn = ((t1 + t2) / 2).mean()
            metrics["tcn"] = tcn.item()
            loss = loss + self.tcnweight * tcn
        if self.langweight > 0 and bool(has_label.any()):
            r = self.lang_rew
            pos = [r(e0, eg, lang), r(e0, es1, lang), r(e0, es2, lang)]
            negs = [[r(e0, e0, lang)], [r(e0, es0, lang)], [r(e0, es1, lang)]]
            for _ in range(3):
                for k, later in enumerate((eg, es1, es2)):
                    idx = perm()
                    negs[k].append(r(e0[idx], later[idx], lang))
            terms = []
            for p, n in zip(pos, negs):
                n = torch.exp(torch.stack(n, -1)).sum(-1)
                terms.append(-torch.log(EPS + torch.exp(p) / (EPS + torch.exp(p) + n)))
            lang_loss = ((sum(terms) / 3) * has_label.float()).mean()
            metrics["lang"] = lang_loss.item()
            loss = loss + self.langweight * lang_loss
        return loss, metrics
