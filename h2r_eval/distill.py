"""Positive controls of known quality: ``distilled-vit-tiny``, random-vit-tiny taught the task state.

The network of ``random-vit-tiny`` (the same timm ViT-tiny/16, the same seeded initialisation, input
size, preprocessing and CLS feature) is trained by regression from a suite's expert-demo frames to
each frame's task-frame state (:meth:`h2r_envs.core.H2REnv.task_frame` of the recorded privileged
state: no velocities, rotations as ``q q^T``; standardised per task, one linear head per task on the
CLS feature), then frozen. Trained longer, its features say more about the state, so the encoders
built at a growing share ``F`` of one training budget make a ladder whose order is known before any
rollout: ``random-vit-tiny`` (F = 0) < ``F = 0.1`` < ``0.3`` < ``1`` < ``oracle-state``.

Every fraction is a snapshot of one training run (one cosine schedule over the whole budget): the
encoder at ``F`` is that run's network after ``round(F * steps)`` steps. The run is resumable (its
state under ``$H2R_HOME/pretrain/<name>/``); a second call for a built fraction returns at once.

Frames come from demos of training seeds only: seeds ``0 .. n_demos - 1`` of the recipe without the
probe's held-out seeds (:func:`h2r_eval.probe.probe_split` of the run preset's demos), recorded
with the run preset's cameras, image size and the given env options -- never an evaluation seed
(``100000 + i``). The card (``$H2R_HOME/cards/<name>.toml``) lists the suite and the seeds.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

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
    """How ``distilled-vit-tiny`` is made. Every field is written into its report and card."""

    base: str = "random-vit-tiny"
    """The built-in encoder whose network is trained (and whose initialisation it starts from)."""
    run_preset: str = "quick"
    """The run preset whose frames (image size, cameras, encoder input size) the encoder sees."""
    n_demos: int = 40
    """Demo seeds ``0 .. n_demos - 1`` per task, less the probe's held-out seeds."""
    steps: int = 1000
    """Optimiser steps of the whole budget (``F = 1``)."""
    batch_size: int = 64
    """Frames per step (drawn uniformly over every task and camera)."""
    lr: float = 5e-4
    """Peak learning rate (AdamW)."""
    weight_decay: float = 0.05
    """AdamW weight decay."""
    warmup_steps: int = 50
    """Linear warm-up before the cosine decay over ``steps``."""
    shift: int = 4
    """Random-shift augmentation: the encoder input is padded by this many pixels (edge values) and
    cropped back at a random offset (0: none)."""
    seed: int = 0
    """Seeds the heads, batches and shifts (the network starts from ``base``'s own seeded init)."""
    save_every: int = 100
    """Steps between resumable training-state saves."""

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


RECIPE = DistillRecipe()
#: A recipe for tests: seconds, not minutes.
SMOKE_RECIPE = DistillRecipe(run_preset="smoke", n_demos=3, steps=6, batch_size=8, warmup_steps=1, save_every=2)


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
    """The training run's name: ``distilled-vit-tiny-<suite>`` plus the env options' values."""
    return NAME + f"-{suite}" + "".join(f"-{v}" for _, v in sorted((env_options or {}).items()))


def encoder_name(suite: str, fraction: float, env_options: dict[str, Any] | None = None) -> str:
    """``distilled-vit-tiny-cortexbench-f0.3``: the encoder (card) built at ``fraction``."""
    return f"{run_name(suite, env_options)}-f{check_fraction(fraction):g}"


def snapshot_step(fraction: float, steps: int) -> int:
    return max(1, int(round(fraction * steps)))


# --- data --------------------------------------------------------------------------------------
@dataclass
class TaskFrames:
    """One task's distillation data: frames of every camera and the standardised targets."""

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

    def standardise(self) -> None:
        y = np.concatenate(self.targets)
        std = y.std(0)
        self.keep = std > 1e-4 * max(1.0, float(np.abs(y).max()))
        self.mean, self.std = y.mean(0)[self.keep], std[self.keep]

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
    assert all(0 <= s < EVAL_SEED_BASE for s in seeds)
    return seeds


def load_frames(suite: str, recipe: DistillRecipe, *, env_options: dict[str, Any] | None = None,
                progress: bool = True, workers: int = 1, heldout: bool = False) -> tuple[list[TaskFrames], int]:
    """Record (or reuse) the demos and load their frames and targets, per task of ``suite``.

    ``heldout=True`` loads the probe's held-out seeds instead (to report the heads' held-out R²).

    Returns:
        The tasks' data and the encoder input size of the run preset.
    """
    from h2r_eval.probe import probe_split

    store = DemoStore()
    out, sizes = [], set()
    for spec in suite_specs(suite):
        cameras, image_size, input_size, n_run = demo_plan(spec, recipe.run_preset)
        sizes.add(input_size)
        seeds = sorted(probe_split(n_run)[1]) if heldout else distill_seeds(recipe, n_run)
        for s in seeds:
            if s >= EVAL_SEED_BASE:  # never: the evaluation seeds are what the encoder is judged on
                raise ConfigError(f"seed {s} is an evaluation seed; distillation takes demo seeds only")
        demos, _ = store.record(spec.env_id, seeds, cameras=cameras, image_size=image_size,
                                env_options=env_options, progress=progress, workers=workers)
        frames, targets = [], []
        for seed in seeds:
            ep = demos.episode(seed)
            y = task_frame_targets(spec, ep.state)
            for cam in cameras:
                frames.append(ep.pixels[cam])
                targets.append(y)
        out.append(TaskFrames(spec.env_id, frames, targets, seeds))
    if len(sizes) != 1:
        raise ConfigError(f"the tasks of {suite} use several encoder input sizes at {recipe.run_preset}: {sorted(sizes, key=str)}")
    return out, sizes.pop()


# --- training ----------------------------------------------------------------------------------
class Distiller:
    """The training run of one suite (and env options): network, heads, optimiser, resumable state."""

    def __init__(self, suite: str, recipe: DistillRecipe, tasks: list[TaskFrames], input_size: int,
                 out_dir: Path):
        from encoders.builtin import make_random

        self.suite, self.recipe, self.tasks, self.out_dir = suite, recipe, tasks, Path(out_dir)
        self.encoder = make_random(recipe.base, input_size=input_size)
        self.model = self.encoder.model.train().requires_grad_(True)
        for t in tasks:
            t.standardise()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(recipe.seed)
            self.heads = torch.nn.ModuleList([torch.nn.Linear(self.encoder.dim, int(t.keep.sum())) for t in tasks])
        params = list(self.model.parameters()) + list(self.heads.parameters())
        self.opt = torch.optim.AdamW(params, lr=recipe.lr, weight_decay=recipe.weight_decay)
        # every (task, episode, camera) block of frames in one index: (block, row) per frame
        self.blocks = [(ti, f, t.z(y)) for ti, t in enumerate(tasks) for f, y in zip(t.frames, t.targets)]
        sizes = np.array([len(f) for _, f, _ in self.blocks])
        self.starts = np.concatenate([[0], np.cumsum(sizes)])
        self.n_frames = int(self.starts[-1])
        self.step, self.losses = 0, []
        self.gen = torch.Generator().manual_seed(recipe.seed)

    @property
    def state_path(self) -> Path:
        return self.out_dir / "train_state.pt"

    def save_state(self) -> None:
        state = {"model": self.model.state_dict(), "heads": self.heads.state_dict(), "optimizer": self.opt.state_dict(),
                 "step": self.step, "losses": self.losses, "torch_rng": self.gen.get_state(),
                 "recipe": json.dumps(self.recipe.as_dict())}
        atomic_write(self.state_path, lambda f: torch.save(state, f))

    def load_state(self) -> bool:
        if not self.state_path.exists():
            return False
        state = torch.load(self.state_path, map_location="cpu", weights_only=True)
        if json.loads(state["recipe"]) != self.recipe.as_dict():
            raise ConfigError(f"{self.state_path} was made with another recipe; move it away to start again")
        self.model.load_state_dict(state["model"])
        self.heads.load_state_dict(state["heads"])
        self.opt.load_state_dict(state["optimizer"])
        self.step, self.losses = int(state["step"]), list(state["losses"])
        self.gen.set_state(state["torch_rng"])
        return True

    def lr_at(self, step: int) -> float:
        r = self.recipe
        if step < r.warmup_steps:
            return r.lr * (step + 1) / r.warmup_steps
        progress = (step - r.warmup_steps) / max(1, r.steps - r.warmup_steps)
        return r.lr * 0.5 * (1 + math.cos(math.pi * min(1.0, progress)))

    def _inputs(self, frames: np.ndarray, *, augment: bool) -> torch.Tensor:
        x = self.encoder.preprocess_float(torch.from_numpy(np.ascontiguousarray(frames)).permute(0, 3, 1, 2).float() / 255.0)
        pad = self.recipe.shift if augment else 0
        if not pad:
            return x
        s = x.shape[-1]
        padded = F.pad(x, (pad, pad, pad, pad), mode="replicate")
        offsets = torch.randint(0, 2 * pad + 1, (len(x), 2), generator=self.gen)
        return torch.stack([padded[i, :, dy:dy + s, dx:dx + s] for i, (dy, dx) in enumerate(offsets.tolist())])

    def train_step(self) -> float:
        for group in self.opt.param_groups:
            group["lr"] = self.lr_at(self.step)
        rows = torch.randint(0, self.n_frames, (self.recipe.batch_size,), generator=self.gen).numpy()
        rows.sort()
        block = np.searchsorted(self.starts, rows, side="right") - 1
        frames = np.stack([self.blocks[b][1][r - self.starts[b]] for b, r in zip(block, rows)])
        feats = self.model.forward_features(self._inputs(frames, augment=True))[:, 0]
        loss = feats.new_zeros(())
        for ti in sorted({self.blocks[b][0] for b in block}):
            sel = [i for i, b in enumerate(block) if self.blocks[b][0] == ti]
            y = torch.from_numpy(np.stack([self.blocks[block[i]][2][rows[i] - self.starts[block[i]]] for i in sel]))
            loss = loss + F.mse_loss(self.heads[ti](feats[sel]), y, reduction="sum") / y.shape[1]
        loss = loss / len(rows)
        self.opt.zero_grad()
        loss.backward()
        self.opt.step()
        self.step += 1
        self.losses.append(float(loss.detach()))
        return self.losses[-1]

    @torch.no_grad()
    def r2(self, tasks: list[TaskFrames]) -> dict[str, float]:
        """Per task, the heads' R² (mean over target dimensions) on ``tasks``' frames, standardised
        with this run's statistics."""
        self.model.eval()
        out = {}
        for ti, (mine, t) in enumerate(zip(self.tasks, tasks)):
            pred, true = [], []
            for f, y in zip(t.frames, t.targets):
                for i in range(0, len(f), 128):
                    pred.append(self.heads[ti](self.model.forward_features(self._inputs(f[i:i + 128], augment=False))[:, 0]).numpy())
                true.append(mine.z(y))
            out[t.env_id] = r2_score(np.concatenate(true), np.concatenate(pred))
        self.model.train()
        return out

    def encoder_weights(self) -> dict[str, torch.Tensor]:
        return {k: v.detach().clone().contiguous() for k, v in self.model.state_dict().items()}


def r2_score(y: np.ndarray, pred: np.ndarray) -> float:
    """R² of predictions of standardised targets against the variance they were standardised with
    (the fit frames'): ``1 - mean((y - pred)²)`` over every column. A handful of held-out episodes can
    have almost no variance in a column (an object at rest), which would make the usual per-column
    ``SS_res / SS_tot`` explode; predicting the fit mean scores about 0 here, a perfect fit 1."""
    return float(1.0 - np.mean((np.asarray(y, np.float64) - np.asarray(pred, np.float64)) ** 2))


# --- outputs -----------------------------------------------------------------------------------
def _write_encoder(name: str, weights: dict[str, torch.Tensor], *, suite: str, fraction: float, step: int,
                   recipe: DistillRecipe, input_size: int, tasks: list[TaskFrames], env_options: dict,
                   report: dict[str, Any]) -> Path:
    """The encoder's weights (``$H2R_HOME/weights/<name>.safetensors``), card and report."""
    from safetensors.torch import save

    from encoders.cards import local_cards_dir
    from encoders.checkpoints import record_sha256

    weights_path = h2r_home() / "weights" / f"{name}.safetensors"
    atomic_write(weights_path, lambda f: f.write(save(weights)))
    digest = record_sha256(weights_path)
    seeds = "; ".join(f"{t.env_id} seeds {_ranges(t.seeds)}" for t in tasks)
    options = "".join(f" --env-option {k}={v}" for k, v in sorted(env_options.items()))
    command = f"h2r-eval pretrain --preset {NAME} --suite {suite} --fraction {fraction:g}{options}"
    card = "\n".join([
        f'name = "{name}"',
        f"description = {json.dumps(f'positive control: random-vit-tiny distilled to the {suite} task-frame state for {fraction:g} of the budget ({step} of {recipe.steps} steps), frozen')}",
        'architecture = "timm:vit_tiny_patch16_224"',
        'format = "timm"',
        f'weights_file = "{name}.safetensors"',
        f"source = {json.dumps('built locally by `' + command + '`')}",
        f"build_command = {json.dumps(command)}",
        f'sha256 = "{digest}"',
        f"input_size = {input_size}",
        'pooling = "cls"',
        f"pretraining = {json.dumps(f'regression to the task-frame state of suite {suite} from demo frames of training seeds only ({seeds}; {recipe.run_preset} preset frames{options}); never an evaluation seed')}",
        "",
        "[arch_kwargs]",
        f"img_size = {input_size}",
        "",
    ])
    card_path = local_cards_dir() / f"{name}.toml"
    atomic_write_text(card_path, card)
    report.update(card=str(card_path), weights=str(weights_path), sha256=digest)
    atomic_write_json(h2r_home() / "pretrain" / run_name(suite, env_options) / f"report-f{fraction:g}.json", report)
    return card_path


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


def _snapshot(run: Distiller, fraction: float, heldout: list[TaskFrames], env_options: dict, input_size: int,
              train_seconds: float) -> dict[str, Any]:
    """Write the encoder as it is now (fraction ``fraction``) and return its report."""
    name = encoder_name(run.suite, fraction, env_options)
    r2_held = run.r2(heldout)
    report = {"name": name, "suite": run.suite, "fraction": fraction, "step": run.step, "recipe": run.recipe.as_dict(),
              "env_options": env_options, "input_size": input_size, "frames": run.n_frames,
              "demo_seeds": {t.env_id: t.seeds for t in run.tasks}, "heldout_seeds": {t.env_id: t.seeds for t in heldout},
              "targets": {t.env_id: int(t.keep.sum()) for t in run.tasks},
              "loss_first": run.losses[0] if run.losses else None,
              "loss_last_mean": float(np.mean(run.losses[-20:])) if run.losses else None,
              "heldout_r2": r2_held, "heldout_r2_mean": float(np.mean(list(r2_held.values()))),
              "train_seconds": round(train_seconds, 1)}
    _write_encoder(name, run.encoder_weights(), suite=run.suite, fraction=fraction, step=run.step, recipe=run.recipe,
                   input_size=input_size, tasks=run.tasks, env_options=env_options, report=report)
    return report


def distill(suite: str, fraction: float = 1.0, *, recipe: DistillRecipe = RECIPE, env_options: dict | None = None,
            progress: bool = True, workers: int = 1, log=None) -> dict[str, Any]:
    """Build (or return) ``distilled-vit-tiny`` for ``suite`` at ``fraction`` of the budget.

    The run's snapshots at the ladder's fractions are written as it passes them, so building ``1``
    also builds ``0.1`` and ``0.3``. A fraction the saved run has already passed without a snapshot
    is rebuilt by replaying the run from the start up to it (the same steps: the same weights).

    Returns:
        The report of that fraction: ``name``, ``card``, ``weights``, held-out R² per task, losses, timings;
        ``cached`` when it was built before.
    """
    from encoders.cards import local_cards_dir

    fraction = check_fraction(fraction)
    env_options = dict(env_options or {})
    log = log or (lambda text: print(text, flush=True))
    suite_specs(suite)  # an unknown suite is refused before any work
    name = encoder_name(suite, fraction, env_options)
    out_dir = h2r_home() / "pretrain" / run_name(suite, env_options)
    report_path = out_dir / f"report-f{fraction:g}.json"
    if report_path.is_file() and (h2r_home() / "weights" / f"{name}.safetensors").is_file() \
            and (local_cards_dir() / f"{name}.toml").is_file():
        return {**json.loads(report_path.read_text()), "cached": True}
    t0 = time.perf_counter()
    tasks, input_size = load_frames(suite, recipe, env_options=env_options, progress=progress, workers=workers)
    heldout, _ = load_frames(suite, recipe, env_options=env_options, progress=progress, workers=workers, heldout=True)
    run = Distiller(suite, recipe, tasks, input_size, out_dir)
    target = snapshot_step(fraction, recipe.steps)
    resumed, persist = run.load_state(), True
    if run.step > target:  # this fraction was passed without a snapshot: replay from the start, in memory
        log(f"[distill] the saved run is at step {run.step}; replaying steps 1-{target} for fraction {fraction:g}")
        run = Distiller(suite, recipe, tasks, input_size, out_dir)
        resumed, persist = False, False
    snapshots = {snapshot_step(f, recipe.steps): f for f in (*LADDER_FRACTIONS, fraction)}
    snapshots[target] = fraction
    log(f"[distill] {NAME} on {suite}: {run.n_frames} frames of {sum(len(t.seeds) for t in tasks)} demos, "
        f"step {run.step} -> {target} of {recipe.steps}" + (" (resumed)" if resumed else ""))
    reports: dict[float, dict] = {}
    bar = progress_bar(total=target, initial=run.step, desc=f"distill {suite}", unit="step", enabled=progress, leave=True)
    t_train = last_line = time.perf_counter()
    while run.step < target:
        loss = run.train_step()
        bar.update(1)
        bar.set_postfix(loss=f"{loss:.4f}")
        if progress and bar.disable and time.perf_counter() - last_line > 60:  # not a terminal: a line a minute
            log(f"[distill] step {run.step}/{target}, loss {np.mean(run.losses[-20:]):.4f}")
            last_line = time.perf_counter()
        if run.step in snapshots:
            f = snapshots[run.step]
            reports[f] = _snapshot(run, f, heldout, env_options, input_size, time.perf_counter() - t_train)
            log(f"[distill] {reports[f]['name']}: step {run.step}, held-out R² {reports[f]['heldout_r2_mean']:.3f}")
        if persist and (run.step % recipe.save_every == 0 or run.step == target):
            run.save_state()
    bar.close()
    if fraction not in reports:  # the saved run stopped exactly here (its card was removed since)
        reports[fraction] = _snapshot(run, fraction, heldout, env_options, input_size, 0.0)
    return {**reports[fraction], "wall_seconds": round(time.perf_counter() - t0, 1)}
