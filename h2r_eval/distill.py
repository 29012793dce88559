"""Positive controls of known quality: ``distilled-vit-tiny``, random-vit-tiny taught the task state.

The network of ``random-vit-tiny`` (the same timm ViT-tiny/16, the same seeded initialisation, input
size, preprocessing and CLS feature) is trained by regression from a suite's expert-demo frames to
each frame's task-frame state (:meth:`h2r_envs.core.H2REnv.task_frame` of the recorded privileged
state: no velocities, rotations as ``q q^T``; the dimensions that vary, standardised per task; one
linear head per task on the CLS feature, initialised by ridge regression on random-vit-tiny's own
features), then frozen. Its first blocks stay random-vit-tiny's; the last
:attr:`DistillRecipe.trainable_blocks` blocks and the final norm are trained (on this CPU a whole
ViT trained from scratch on these frames did not decode the state better than random-vit-tiny's
features within an hour: see docs/VALIDITY.md, Resolution). The frozen blocks' output tokens are
computed once per frame, so a step costs the trained blocks only.

``--fraction F`` is the encoder trained for that share of the budget (``round(F * steps)`` steps,
with its own warm-up and cosine schedule); trained longer, its features say more about the state,
so ``F = 0.1 < 0.3 < 1`` is a ladder whose order is known before any rollout, ``random-vit-tiny``
its ``F = 0``. Each fraction's run is resumable (``$H2R_HOME/pretrain/<name>/f<F>/``); a second call
for a built fraction returns at once.

Frames come from demos of training seeds only: seeds ``0 .. n_demos - 1`` less the probe's held-out
seeds (:func:`h2r_eval.probe.probe_split` of the run preset's demos), recorded with the run preset's
cameras, image size and the given env options -- never an evaluation seed (``100000 + i``). The card
(``$H2R_HOME/cards/<name>.toml``) lists the suite and the seeds.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
import torch
import torch.nn.functional as F

from h2r_base.devices import resolve_device
from h2r_base.errors import ConfigError
from h2r_base.plugins import resolve
from h2r_base.progress import progress_bar
from h2r_base.storage import atomic_write, atomic_write_json, atomic_write_text, h2r_home
from h2r_envs.specs import TaskSpec, suite_specs
from h2r_eval.data import DemoStore
from h2r_eval.rollout import EVAL_SEED_BASE

NAME = "distilled-vit-tiny"
#: The fractions ``h2r-eval validate --ladder`` runs (0 is ``random-vit-tiny`` itself).
LADDER_FRACTIONS = (0.1, 0.3, 1.0)


@dataclass(frozen=True)
class DistillRecipe:
    """How ``distilled-vit-tiny`` is made. Every field is written into its report."""

    base: str = "random-vit-tiny"
    """The built-in encoder whose network is trained (and whose initialisation it starts from)."""
    run_preset: str = "quick"
    """The run preset whose frames (image size, cameras, encoder input size) the encoder sees."""
    n_demos: int = 200
    """Demo seeds ``0 .. n_demos - 1`` per task, less the probe's held-out seeds (more placements of
    the objects: 40 demos per task fit the training frames and generalised no better than random)."""
    frame_stride: int = 3
    """Every this many frames of an episode (neighbouring frames are near copies)."""
    trainable_blocks: int = 4
    """Transformer blocks trained, counted from the last (with the final norm); the others stay random."""
    steps: int = 1500
    """Optimiser steps of the whole budget (``F = 1``)."""
    batch_size: int = 128
    """Frames per step (drawn uniformly over every task and camera)."""
    lr: float = 1e-3
    """Peak learning rate (AdamW) of the trained blocks and the heads."""
    weight_decay: float = 0.05
    """AdamW weight decay."""
    warmup_steps: int = 50
    """Linear warm-up (at most a tenth of a run) before the cosine decay to 0."""
    seed: int = 0
    """Seeds the batches (the network starts from ``base``'s own seeded initialisation)."""
    save_every: int = 200
    """Steps between resumable training-state saves."""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


RECIPE = DistillRecipe()
#: A recipe for tests: seconds, not minutes.
SMOKE_RECIPE = DistillRecipe(run_preset="smoke", n_demos=3, frame_stride=2, trainable_blocks=1, steps=10,
                             batch_size=8, warmup_steps=1, save_every=2)


def check_fraction(fraction: float) -> float:
    """``fraction`` as a float in (0, 1]; raises :class:`ConfigError` otherwise."""
    try:
        f = float(fraction)
    except (TypeError, ValueError):
        raise ConfigError(f"--fraction must be a number in (0, 1], got {fraction!r}") from None
    if not 0.0 < f <= 1.0 or math.isnan(f):
        raise ConfigError(f"--fraction must be in (0, 1], got {fraction!r} (0 is random-vit-tiny itself)")
    return f


def run_name(suite: str, env_options: dict[str, Any] | None = None) -> str:
    """``distilled-vit-tiny-<suite>`` plus the env options' values (``-delta`` for dense RLBench demos)."""
    return NAME + f"-{suite}" + "".join(f"-{v}" for _, v in sorted((env_options or {}).items()))


def encoder_name(suite: str, fraction: float, env_options: dict[str, Any] | None = None) -> str:
    """``distilled-vit-tiny-cortexbench-f0.3``: the encoder (card) built at ``fraction``."""
    return f"{run_name(suite, env_options)}-f{check_fraction(fraction):g}"


# --- data --------------------------------------------------------------------------------------
#: A task-frame quantity whose standard deviation over the frames is below this is left out of the
#: targets: the quantities are metres, sin / cos, ``q q^T`` entries and openings in [0, 1], so 0.005
#: is 5 mm or about half a degree; standardised, such a dimension would weigh as much as a position
#: while holding only simulation jitter (a resting object's rotation varies by 1e-4).
MIN_TARGET_STD = 0.005


def varying_dims(y: np.ndarray) -> np.ndarray:
    """The target dimensions of ``y`` ``(N, k)`` that vary by at least :data:`MIN_TARGET_STD`."""
    return np.asarray(y).std(0) >= MIN_TARGET_STD


@dataclass
class TaskFrames:
    """One task's distillation data: frames of every camera and the task-frame targets."""

    env_id: str
    frames: list[np.ndarray]
    """Per (episode, camera): uint8 ``(T, S, S, 3)``."""
    targets: list[np.ndarray]
    """Per (episode, camera): the episode's task-frame targets ``(T, k)`` (raw)."""
    seeds: list[int]
    keep: np.ndarray | None = None
    """Target dimensions that vary (set by :meth:`standardise`)."""
    mean: np.ndarray | None = None
    std: np.ndarray | None = None

    @property
    def n_targets(self) -> int:
        """How many target dimensions vary (after :meth:`standardise`)."""
        if self.keep is None:
            raise RuntimeError("standardise() first")
        return int(self.keep.sum())

    def standardise(self) -> None:
        y = np.concatenate(self.targets)
        self.keep = varying_dims(y)
        self.mean, self.std = y.mean(0)[self.keep], y.std(0)[self.keep]

    def z(self, y: np.ndarray) -> np.ndarray:
        return ((y[:, self.keep] - self.mean) / self.std).astype(np.float32)


def task_frame_targets(spec: TaskSpec, states: np.ndarray) -> np.ndarray:
    """The task-frame quantities of recorded privileged states (the env class's :meth:`task_frame`)."""
    return np.asarray(resolve(spec.entry_point).task_frame(states), np.float32)


def demo_plan(spec: TaskSpec, run_preset: str):
    """``(cameras, image_size, encoder_input_size, n_demos)`` of ``spec``'s demos at ``run_preset``."""
    from h2r_eval.presets import get_preset

    preset = get_preset(run_preset).for_task(spec)
    return tuple(preset.cameras or spec.default_cameras), preset.image_size, preset.encoder_input_size, preset.n_demos


def distill_seeds(recipe: DistillRecipe, run_n_demos: int) -> list[int]:
    """The demo seeds whose frames train the encoder: ``0 .. n - 1`` less the probe's held-out seeds."""
    from h2r_eval.probe import probe_split

    _, heldout = probe_split(run_n_demos)
    seeds = [s for s in range(max(recipe.n_demos, run_n_demos)) if s not in heldout]
    if seeds and seeds[-1] >= EVAL_SEED_BASE:  # never: the evaluation seeds are what the encoder is judged on
        raise ConfigError(f"seed {seeds[-1]} is an evaluation seed; distillation takes demo seeds only")
    return seeds


def load_frames(suite: str, recipe: DistillRecipe, *, env_options: dict[str, Any] | None = None,
                progress: bool = True, workers: int = 1) -> tuple[list[TaskFrames], int]:
    """Record (or reuse) the training demos and load their frames (every ``frame_stride``-th) and
    targets, per task of ``suite``.

    Returns:
        The tasks' data and the encoder input size of the run preset.
    """
    store = DemoStore()
    out, sizes = [], set()
    for spec in suite_specs(suite):
        cameras, image_size, input_size, n_run = demo_plan(spec, recipe.run_preset)
        sizes.add(input_size)
        seeds = distill_seeds(recipe, n_run)
        demos, _ = store.record(spec.env_id, seeds, cameras=cameras, image_size=image_size,
                                env_options=env_options, progress=progress, workers=workers)
        frames, targets = [], []
        for seed in seeds:
            ep = demos.episode(seed)
            y = task_frame_targets(spec, ep.state)[:: recipe.frame_stride]
            for cam in cameras:
                frames.append(ep.pixels[cam][:: recipe.frame_stride])
                targets.append(y)
        out.append(TaskFrames(spec.env_id, frames, targets, seeds))
    if len(sizes) != 1:
        raise ConfigError(f"the tasks of {suite} use several encoder input sizes at {recipe.run_preset}: "
                          f"{sorted(sizes, key=str)}")
    return out, sizes.pop()


# --- training ----------------------------------------------------------------------------------
class Distiller:
    """One fraction's training run: the network's trained blocks, the heads, the optimiser, its state."""

    def __init__(self, suite: str, recipe: DistillRecipe, tasks: list[TaskFrames], input_size: int, steps: int,
                 out_dir: Path, *, progress: bool = True):
        from encoders.base import TimmViTEncoder
        from encoders.builtin import make_random

        self.suite, self.recipe, self.tasks, self.steps, self.out_dir = suite, recipe, tasks, steps, Path(out_dir)
        self.device = resolve_device(None)  # $H2R_DEVICE (--device), else CUDA when torch sees it
        self.encoder = cast(TimmViTEncoder, make_random(recipe.base, input_size=input_size, device=self.device))
        model = self.encoder.model
        k = recipe.trainable_blocks
        if not 1 <= k <= len(model.blocks):
            raise ConfigError(f"trainable_blocks must be in 1..{len(model.blocks)}, got {k}")
        self.frozen, self.trained = list(model.blocks[:-k]), list(model.blocks[-k:])
        self.train_modules = torch.nn.ModuleList([*self.trained, model.norm]).train().requires_grad_(True)
        for t in tasks:
            t.standardise()
        # the frozen blocks' tokens of every frame, once: (task, episode-camera) -> (T, N, D)
        self.tokens = [[self.prefix(f) for f in progress_bar(t.frames, desc=f"tokens {t.env_id}", enabled=progress)]
                       for t in tasks]
        self.heads = torch.nn.ModuleList([torch.nn.Linear(self.encoder.dim, t.n_targets) for t in tasks]).to(self.device)
        self.init_heads()
        params = list(self.train_modules.parameters()) + list(self.heads.parameters())
        self.opt = torch.optim.AdamW(params, lr=recipe.lr, weight_decay=recipe.weight_decay)
        self.x = [np.concatenate(tok) for tok in self.tokens]
        self.y = [np.concatenate([t.z(v) for v in t.targets]) for t in tasks]
        self.starts = np.concatenate([[0], np.cumsum([len(x) for x in self.x])])
        self.n_frames = int(self.starts[-1])
        self.step, self.losses = 0, list[float]()
        self.gen = torch.Generator().manual_seed(recipe.seed)

    @torch.no_grad()
    def prefix(self, frames: np.ndarray) -> np.ndarray:
        """The frozen blocks' output tokens for uint8 frames (timm's ``forward_features`` up to them)."""
        from encoders.architectures import vit_input_tokens

        m, out = self.encoder.model, []
        for i in range(0, len(frames), 128):
            x = vit_input_tokens(m, self.encoder.preprocess(frames[i:i + 128]))
            for block in self.frozen:
                x = block(x)
            out.append(x.cpu().numpy())
        return np.concatenate(out)

    def features(self, tokens: np.ndarray | torch.Tensor) -> torch.Tensor:
        """The CLS feature (after the final norm) from frozen-block tokens."""
        x = torch.as_tensor(tokens).to(self.device)
        for block in self.trained:
            x = block(x)
        return self.encoder.model.norm(x)[:, 0]

    @torch.no_grad()
    def _all_features(self, tokens: np.ndarray) -> np.ndarray:
        return np.concatenate([self.features(tokens[i:i + 512]).cpu().numpy() for i in range(0, len(tokens), 512)])

    @torch.no_grad()
    def init_heads(self) -> None:
        """Each head as the ridge regression of its standardised targets on the initial features (so the
        run starts from what random-vit-tiny's features already hold and training adds to it)."""
        from h2r_eval.probe import ridge_fit

        for ti, t in enumerate(self.tasks):
            x = np.concatenate([self._all_features(tok) for tok in self.tokens[ti]]).astype(np.float64)
            y = np.concatenate([t.z(v) for v in t.targets]).astype(np.float64)
            w, b = ridge_fit(x, y, 1e-2 * len(x))
            self.heads[ti].weight.copy_(torch.from_numpy(w.T.astype(np.float32)))
            self.heads[ti].bias.copy_(torch.from_numpy(b.astype(np.float32)))

    @property
    def state_path(self) -> Path:
        return self.out_dir / "train_state.pt"

    def save_state(self) -> None:
        state = {"trained": self.train_modules.state_dict(), "heads": self.heads.state_dict(),
                 "optimizer": self.opt.state_dict(), "step": self.step, "losses": self.losses,
                 "torch_rng": self.gen.get_state(), "recipe": json.dumps(self.recipe.as_dict())}
        atomic_write(self.state_path, lambda f: torch.save(state, f))

    def load_state(self) -> bool:
        if not self.state_path.exists():
            return False
        state = torch.load(self.state_path, map_location="cpu", weights_only=True)
        if json.loads(state["recipe"]) != self.recipe.as_dict():
            raise ConfigError(f"{self.state_path} was made with another recipe; move it away to start again")
        self.train_modules.load_state_dict(state["trained"])
        self.heads.load_state_dict(state["heads"])
        self.opt.load_state_dict(state["optimizer"])
        self.step, self.losses = int(state["step"]), list(state["losses"])
        self.gen.set_state(state["torch_rng"])
        return True

    def lr_at(self, step: int) -> float:
        """Linear warm-up, then a cosine decay to 0 over this run's steps."""
        r = self.recipe
        warmup = max(1, min(r.warmup_steps, self.steps // 10))
        if step < warmup:
            return r.lr * (step + 1) / warmup
        progress = (step - warmup) / max(1, self.steps - warmup)
        return r.lr * 0.5 * (1 + math.cos(math.pi * min(1.0, progress)))

    def train_step(self) -> float:
        for group in self.opt.param_groups:
            group["lr"] = self.lr_at(self.step)
        rows = torch.randint(0, self.n_frames, (self.recipe.batch_size,), generator=self.gen).numpy()
        task_of = np.searchsorted(self.starts, rows, side="right") - 1
        loss = torch.zeros((), device=self.device)
        for ti in np.unique(task_of):
            r = rows[task_of == ti] - self.starts[ti]
            y = torch.from_numpy(self.y[ti][r]).to(self.device)
            loss = loss + F.mse_loss(self.heads[ti](self.features(self.x[ti][r])), y, reduction="sum") / y.shape[1]
        loss = loss / len(rows)
        self.opt.zero_grad()
        loss.backward()
        self.opt.step()
        self.step += 1
        self.losses.append(float(loss.detach()))
        return self.losses[-1]

    def encoder_weights(self) -> dict[str, torch.Tensor]:
        return {k: v.detach().cpu().clone().contiguous() for k, v in self.encoder.model.state_dict().items()}


def r2_score(y: np.ndarray, pred: np.ndarray) -> float:
    """R² of predictions of standardised targets against the variance they were standardised with
    (the fit frames'): ``1 - mean((y - pred)²)`` over every column. A handful of held-out episodes can
    have almost no variance in a column (an object at rest), which would make the usual per-column
    ``SS_res / SS_tot`` explode; predicting the fit mean scores about 0 here, a perfect fit 1."""
    return float(1.0 - np.mean((np.asarray(y, np.float64) - np.asarray(pred, np.float64)) ** 2))


# --- outputs -----------------------------------------------------------------------------------
def _ranges(seeds: list[int]) -> str:
    """``0-11,15-39``."""
    out, start = [], None
    for i, s in enumerate(seeds):
        if start is None:
            start = s
        if i + 1 == len(seeds) or seeds[i + 1] != s + 1:
            out.append(f"{start}" if start == s else f"{start}-{s}")
            start = None
    return ",".join(out)


def _write_encoder(run: Distiller, name: str, fraction: float, env_options: dict, input_size: int) -> dict[str, str]:
    """The encoder's weights (``$H2R_HOME/weights/<name>.safetensors``) and card; returns their paths and sha256."""
    from safetensors.torch import save

    from encoders.cards import local_cards_dir
    from encoders.checkpoints import record_sha256

    recipe, suite = run.recipe, run.suite
    weights_path = h2r_home() / "weights" / f"{name}.safetensors"
    weights = run.encoder_weights()
    atomic_write(weights_path, lambda f: f.write(save(weights)))
    digest = record_sha256(weights_path)
    seeds = "; ".join(f"{t.env_id} seeds {_ranges(t.seeds)}" for t in run.tasks)
    options = "".join(f" --env-option {k}={v}" for k, v in sorted(env_options.items()))
    command = f"h2r-eval pretrain --preset {NAME} --suite {suite} --fraction {fraction:g}{options}"
    description = (f"positive control: random-vit-tiny with its last {recipe.trainable_blocks} blocks distilled to "
                   f"the {suite} task-frame state for {fraction:g} of the budget ({run.step} of {recipe.steps} "
                   "steps), frozen")
    pretraining = (f"regression to the task-frame state of suite {suite} from demo frames of training seeds only "
                   f"({seeds}; every {recipe.frame_stride}th frame; {recipe.run_preset} preset frames{options}); "
                   "never an evaluation seed")
    card = "\n".join([
        f'name = "{name}"', f"description = {json.dumps(description)}", 'architecture = "timm:vit_tiny_patch16_224"',
        'format = "timm"', f'weights_file = "{name}.safetensors"',
        f"source = {json.dumps('built locally by `' + command + '`')}", f"build_command = {json.dumps(command)}",
        f'sha256 = "{digest}"', f"input_size = {input_size}", 'pooling = "cls"',
        f"pretraining = {json.dumps(pretraining)}",
        "", "[arch_kwargs]", f"img_size = {input_size}", ""])
    card_path = local_cards_dir() / f"{name}.toml"
    atomic_write_text(card_path, card)
    return {"card": str(card_path), "weights": str(weights_path), "sha256": digest}


def heldout_r2(name: str, suite: str, recipe: DistillRecipe, env_options: dict) -> dict[str, float]:
    """Per task, the probe's R² of encoder ``name`` (:func:`h2r_eval.probe.ridge_r2`, fit on the run preset's
    fit seeds, scored on its held-out seeds): what ``h2r-eval probe`` reports, from the frames directly."""
    import encoders
    from h2r_eval.probe import probe_split, ridge_r2

    enc, store, out = encoders.make(name, device=resolve_device(None)), DemoStore(), {}
    for spec in suite_specs(suite):
        cameras, image_size, _, n_run = demo_plan(spec, recipe.run_preset)
        fit, held = probe_split(n_run)
        demos, _ = store.record(spec.env_id, fit + held, cameras=cameras, image_size=image_size,
                                env_options=env_options, progress=False)
        feats, ys = {}, {}
        for s in fit + held:
            ep = demos.episode(s)
            feats[s] = np.concatenate([enc.encode(ep.pixels[c]).numpy() for c in cameras], axis=-1)
            ys[s] = task_frame_targets(spec, ep.state)
        out[spec.env_id] = ridge_r2([feats[s] for s in fit], [ys[s] for s in fit],
                                    np.concatenate([feats[s] for s in held]), np.concatenate([ys[s] for s in held]))
    return out


def distill(suite: str, fraction: float = 1.0, *, recipe: DistillRecipe = RECIPE, env_options: dict | None = None,
            progress: bool = True, workers: int = 1, log=None) -> dict[str, Any]:
    """Build (or return) ``distilled-vit-tiny`` for ``suite`` at ``fraction`` of the budget.

    Returns:
        The report of that fraction: ``name``, ``card``, ``weights``, the probe's held-out R² per task,
        losses, timings; ``cached`` when it was built before.
    """
    from encoders.cards import local_cards_dir

    fraction = check_fraction(fraction)
    env_options = dict(env_options or {})
    log = log or (lambda text: print(text, flush=True))
    suite_specs(suite)  # an unknown suite is refused before any work
    name = encoder_name(suite, fraction, env_options)
    out_dir = h2r_home() / "pretrain" / run_name(suite, env_options) / f"f{fraction:g}"
    report_path = out_dir / "report.json"
    if report_path.is_file() and (h2r_home() / "weights" / f"{name}.safetensors").is_file() \
            and (local_cards_dir() / f"{name}.toml").is_file():
        report = json.loads(report_path.read_text())
        if report.get("recipe") != recipe.as_dict():
            raise ConfigError(f"{name} was built with another recipe ({report_path}); move "
                              f"{report_path.parent} away to build it again")
        return {**report, "cached": True}
    t0 = time.perf_counter()
    tasks, input_size = load_frames(suite, recipe, env_options=env_options, progress=progress, workers=workers)
    steps = max(1, int(round(fraction * recipe.steps)))
    run = Distiller(suite, recipe, tasks, input_size, steps, out_dir, progress=progress)
    resumed = run.load_state()
    log(f"[distill] {name}: {run.n_frames} frames of {sum(len(t.seeds) for t in tasks)} demos, "
        f"step {run.step} -> {steps}" + (" (resumed)" if resumed else ""))
    bar = progress_bar(total=steps, initial=run.step, desc=f"distill {name}", unit="step", enabled=progress, leave=True)
    t_train = time.perf_counter()
    while run.step < steps:
        loss = run.train_step()
        bar.set_postfix(loss=f"{loss:.4f}", refresh=False)
        bar.update(1)  # in a log: a line every 30 s with the loss (h2r_base.progress)
        if run.step % recipe.save_every == 0 or run.step == steps:
            run.save_state()
    bar.close()
    train_s = time.perf_counter() - t_train
    report = {"name": name, "suite": suite, "fraction": fraction, "step": run.step, "recipe": recipe.as_dict(),
              "env_options": env_options, "input_size": input_size, "frames": run.n_frames,
              "demo_seeds": {t.env_id: t.seeds for t in tasks},
              "targets": {t.env_id: t.n_targets for t in tasks},
              "loss_first": run.losses[0] if run.losses else None,
              "loss_last_mean": float(np.mean(run.losses[-20:])) if run.losses else None,
              "train_seconds": round(train_s, 1)}
    report.update(_write_encoder(run, name, fraction, env_options, input_size))
    report["heldout_r2"] = heldout_r2(name, suite, recipe, env_options)
    report["heldout_r2_mean"] = float(np.mean(list(report["heldout_r2"].values())))
    report["wall_seconds"] = round(time.perf_counter() - t0, 1)
    atomic_write_json(report_path, report)
    log(f"[distill] {name}: {run.step} steps in {train_s:.0f} s, probe R² on held-out demo seeds "
        f"{report['heldout_r2_mean']:.3f}")
    return report
