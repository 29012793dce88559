"""The main job, one encoder at a time: demos -> encoder outputs -> policy -> seeded evaluation -> result file.

:func:`run` validates the request, resolves the protocol of every task (preset + the task's own
overrides + the policy's settings), then for each task and training seed that the result file does
not hold yet: records (or reuses) expert demos, encodes them (or reuses the feature cache), trains
the policy, evaluates it on the shared evaluation seeds and saves the cell.
"""

from __future__ import annotations

import errno
import os
import shutil
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from h2r_base.devices import device_name, resolve_device
from h2r_base.errors import ConfigError
from h2r_base.storage import DiskFullError, check_folder, file_lock, h2r_home
from h2r_envs.core import check_choice, check_env_options, env_option_defaults
from h2r_envs.lighting import LIGHTING_MODES
from h2r_envs.specs import TaskSpec, suite_specs
from h2r_eval import dagger, numerics
from h2r_eval.dagger import check_labellers, dagger_rounds
from h2r_eval.data import DemoSet, DemoStore
from h2r_eval.features import FeatureCache
from h2r_eval.policies import get_policy, load_actor
from h2r_eval.policies.base import CARD_FILE, Actor, PolicyConfig, PolicySpec, TrainContext
from h2r_eval.presets import Preset
from h2r_eval.results import RESULTS_DIR, RunRecord, asset_hash, machine, package_versions
from h2r_eval.rollout import EvalSettings, eval_seeds, evaluate

#: ``RunRequest.demos`` for demos recorded by each task's expert.
EXPERT = "expert"


def periodic_every(preset: Preset, config: PolicyConfig, episodes: list[dict]) -> int | None:
    """The epochs between a preset's periodic evaluations (:attr:`Preset.evaluations`; ``None``: none):
    ``ceil(epochs / evaluations)``, so that with the final policy's there are ``evaluations`` in all
    (100 epochs, 20: every 5; 646, 20: every 33, the 19th at epoch 627)."""
    if not preset.evaluations:
        return None
    epochs = config.epochs_for(sum(len(e["actions"]) for e in episodes))
    return max(1, -(-epochs // preset.evaluations)) if epochs else None


@dataclass
class RunRequest:
    """One run of the harness (one encoder)."""

    encoder: str
    suite: str
    policy: str
    preset: Preset
    tasks: list[str] | None = None
    train_seeds: tuple[int, ...] | None = None
    cameras: tuple[str, ...] | None = None
    lighting: str = "default"
    """Evaluation lighting."""
    demo_lighting: str = "default"
    """Lighting of the recorded demos (``randomized``: training-time light augmentation)."""
    env_options: dict[str, Any] = field(default_factory=dict)
    """Further env constructor options for demos and evaluation (e.g. an action mode)."""
    end_on_success: bool = True
    checkpoint: str | None = None
    policy_options: dict[str, Any] = field(default_factory=dict)
    """Policy settings by field name (``--mode finetune`` is ``{"mode": "finetune"}``); applied last."""
    eval_every: int | None = None
    """Also evaluate every this many epochs (max-over-training, reported only when asked for)."""
    save_policies: Path | None = None
    results_dir: Path = RESULTS_DIR
    demo_store: DemoStore = field(default_factory=DemoStore)
    feature_cache: FeatureCache = field(default_factory=FeatureCache)
    progress: bool = True
    workers: int = 1
    """Processes the demos are recorded and the evaluation envs run in (outcomes do not depend on it)."""
    demos: str = EXPERT
    """Where the training demos come from: ``expert`` (recorded by the task's expert), ``expert+dagger:R``
    (those, then ``R`` DAgger rounds: :mod:`h2r_eval.dagger`) or ``FORMAT:PATH``, a file imported into the
    demo store (``robomimic:low_dim.hdf5``; one task)."""
    until_decided: bool = False
    """Sequential evaluation (:mod:`h2r_eval.sequential`): cells may stop before the preset's episodes;
    part of the configuration, so such a run never shares a result file with a fixed-length one."""
    device: str | None = None
    """Where the encoder and the policy run: ``cpu``, ``cuda`` or ``auto``; ``None``: ``$H2R_DEVICE``, else
    ``auto`` (:func:`h2r_base.devices.resolve_device`). Recorded per cell, not part of the run's id."""
    eval_limit: int | None = None
    """Evaluate only each cell's first this many evaluation seeds now, keeping the cell partial (and its
    trained policy) for a later call (what :func:`h2r_eval.sequential.run_until_decided` steps)."""
    source: dict[str, Any] | None = field(default=None, init=False, repr=False)
    """Set by :meth:`validate`: what the imported file is (``None`` for expert demos)."""
    encoder_card: dict[str, Any] | None = field(default=None, init=False, repr=False)
    """Set by :meth:`validate` when ``encoder`` is a card file: its name, path and hash (part of the
    result's configuration; ``None`` for a registered name)."""

    @property
    def encoder_name(self) -> str:
        """The encoder's name in results and tables (a card file's ``name``)."""
        return self.encoder_card["name"] if self.encoder_card else self.encoder

    def specs(self) -> list[TaskSpec]:
        return suite_specs(self.suite, self.tasks)

    def seeds(self) -> tuple[int, ...]:
        return tuple(self.train_seeds) if self.train_seeds else self.preset.train_seeds

    def policy_config(self, spec: TaskSpec) -> PolicyConfig:
        """The policy's settings for one task: defaults, preset, task overrides, then the request's options."""
        preset = self.preset.for_task(spec)
        policy = get_policy(self.policy)
        return policy.make_config(*preset.policy_layers(self.policy, policy.family), (self.policy_options, True))

    def validate(self) -> None:
        """Check every name and setting before any work starts (raises with the valid choices)."""
        import encoders

        get_policy(self.policy)
        check_choice("lighting", self.lighting, LIGHTING_MODES)
        check_choice("demo lighting", self.demo_lighting, LIGHTING_MODES)
        if self.eval_every is not None and self.eval_every <= 0:
            raise ConfigError(f"eval_every must be a positive number of epochs, got {self.eval_every}")
        encoders.check_encoder(self.encoder, self.checkpoint)
        self.encoder_card = encoders.card_reference(self.encoder)
        specs = self.specs()
        if dagger_rounds(self.demos):
            check_labellers(specs)
        for spec in specs:
            for cam in self.cameras or ():
                check_choice(f"camera of {spec.env_id}", cam, spec.cameras)
            check_env_options(spec, self.env_options)
            set_here = sorted(set(self.env_options) & set(HARNESS_OPTIONS))
            if set_here:
                raise ConfigError(f"--env-option {set_here[0]} is the harness's to set: {HARNESS_OPTIONS[set_here[0]]}")
            self.policy_config(spec)
        # an option set to the env's own default is no option: the run is the default run (same results file)
        defaults = [env_option_defaults(s) for s in specs]
        self.env_options = {k: v for k, v in self.env_options.items()
                            if any(d.get(k, _NO_DEFAULT) != v for d in defaults)}
        sizes = {self.preset.for_task(s).encoder_input_size for s in specs}
        if len(sizes) > 1:
            raise ConfigError(f"the tasks of one run must share the encoder input size, got {sorted(sizes, key=str)}; "
                              "run them separately")
        seeds = self.seeds()
        if not seeds or any(s < 0 for s in seeds):
            raise ConfigError(f"training seeds must be non-negative integers, got {list(seeds)}")
        check_folder(h2r_home(), "$H2R_HOME")
        check_folder(self.results_dir, "--results")
        if self.save_policies is not None:
            check_folder(self.save_policies, "--save-policies")
        if self.source is None:  # an imported file is hashed once, by the first validate
            self.source = describe_source(self)


_NO_DEFAULT = object()
#: Env constructor options a run sets from its own settings, and the flag that sets each.
HARNESS_OPTIONS = {"image_size": "--preset-option image_size=N", "cameras": "--cameras", "lighting": "--lighting",
                   "obs_mode": "the encoder (oracle-state reads the state)", "lazy_pixels": "the evaluation loop",
                   "render_mode": "the evaluation loop"}


def imported_source(request: RunRequest) -> tuple[str, Path] | None:
    """``(format, path)`` of a ``--demos FORMAT:PATH`` request, ``None`` for expert demos."""
    if request.demos == EXPERT or dagger_rounds(request.demos) is not None:
        return None
    fmt, sep, path = request.demos.partition(":")
    if not sep or not fmt or not path:
        raise ConfigError(f"demos must be 'expert', 'expert+dagger:ROUNDS' or FORMAT:PATH (e.g. robomimic:demo.hdf5), "
                          f"got '{request.demos}'")
    return fmt, Path(path)


def describe_source(request: RunRequest) -> dict[str, Any] | None:
    """What an imported demo file is (:func:`importer(fmt).describe`), checked against the run's one task."""
    from h2r_eval.importers import importer

    source = imported_source(request)
    if source is None:
        return None
    fmt, path = source
    module = importer(fmt)
    specs = request.specs()
    if len(specs) != 1:
        raise ConfigError(f"--demos {request.demos}: a demo file holds one task's demos; choose it with --tasks "
                          f"(the run has {len(specs)}: {', '.join(s.task for s in specs)})")
    if request.demo_lighting != "default" or request.env_options:
        raise ConfigError("imported demos are re-rendered at the default lighting and env options; drop "
                          "--demo-lighting / --env-option, or train on expert demos")
    return {**module.describe(path, specs[0].env_id), "path": str(path)}


@dataclass
class TaskPlan:
    """The resolved protocol of one task in a run."""

    spec: TaskSpec
    preset: Preset
    policy_config: PolicyConfig
    cameras: tuple[str, ...]
    eval_seeds: list[int]
    demo_seeds: list[int]


class Run:
    """The state of one run: the request, its encoder and policy, the per-task plans and the record."""

    def __init__(self, request: RunRequest):
        import encoders

        request.validate()
        self.request = request
        self.policy: PolicySpec = get_policy(request.policy)
        self.plans = [self._plan(spec) for spec in request.specs()]
        self.device = resolve_device(request.device)
        self.encoder = encoders.make(request.encoder, request.checkpoint, device=self.device,
                                     input_size=self.plans[0].preset.encoder_input_size)
        if not self.encoder.needs_pixels and any(p.policy_config.reads != "features" for p in self.plans):
            raise ConfigError(f"{request.encoder_name} reads no pixels: it has neither spatial tokens nor a network "
                              f"to fine-tune")
        self.record = RunRecord(self._config(), request.results_dir)
        self.stack = {"packages": package_versions([p.spec for p in self.plans]),
                      "assets": {p.spec.env_id: asset_hash(p.spec) for p in self.plans}}
        recorded = self.record.data["fingerprints"]
        if not recorded:  # a new result file (an existing one keeps what its cells were made with)
            recorded.update(self.stack, encoder=self.encoder.describe())

    def check_stack(self) -> None:
        """Refuse to add cells to a result file made with other package versions or asset files."""
        recorded = self.record.data["fingerprints"]
        for what in ("packages", "assets"):
            theirs, ours = recorded.get(what, {}), self.stack[what]
            changed = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
            if changed:
                raise ConfigError(f"{self.record.path} was made with other {what} ({', '.join(changed)}); move it "
                                  "away or pass another --results to run with this install")

    def machine(self) -> dict[str, Any]:
        """A cell's ``machine`` record: :func:`h2r_eval.results.machine` and the device the networks ran on."""
        return {**machine(), "device": device_name(self.device)}

    def _plan(self, spec: TaskSpec) -> TaskPlan:
        preset = self.request.preset.for_task(spec)
        source = self.request.source
        n_demos = preset.n_demos if source is None else min(preset.n_demos, source["demos"])
        return TaskPlan(spec, preset, self.request.policy_config(spec), tuple(self.request.cameras or preset.cameras or spec.default_cameras),
                        eval_seeds(preset.n_eval_episodes), list(range(n_demos)))

    def _config(self) -> dict[str, Any]:
        """What the result file's id hashes: everything the numbers depend on."""
        r = self.request
        by_task = {p.spec.env_id: p for p in self.plans}
        return {
            "encoder": r.encoder_name,
            "encoder_fingerprint": self.encoder.fingerprint,
            **({"encoder_card": r.encoder_card} if r.encoder_card else {}),
            "suite": r.suite,
            "policy": r.policy,
            "preset": r.preset.name,
            "tasks": list(by_task),
            "train_seeds": list(r.seeds()),
            "lighting": r.lighting,
            "demo_lighting": r.demo_lighting,
            "env_options": dict(r.env_options),
            "eval_every": r.eval_every,
            "end_on_success": r.end_on_success,
            "checkpoint_rule": "final",
            "augmentation": "none",
            "cameras": {k: list(p.cameras) for k, p in by_task.items()},
            "preset_settings": {k: p.preset.as_dict() for k, p in by_task.items()},
            "policy_settings": {k: p.policy_config.as_dict() for k, p in by_task.items()},
            "eval_seeds": {k: p.eval_seeds for k, p in by_task.items()},
            "demo_seeds": {k: p.demo_seeds for k, p in by_task.items()},
            # only for imported demos, so that expert runs keep their ids: the file by its content
            **({"demo_source": {k: f"{r.source['format']}:{r.source['sha256']}" for k in by_task}}
               if r.source is not None else {}),
            **({"until_decided": True} if r.until_decided else {}),
            # only off the default, so that native ids stay: portable kernels make other numbers
            **({"numerics": mode} if (mode := numerics.mode()) != numerics.DEFAULT else {}),
            **({"dagger_rounds": rounds} if (rounds := dagger_rounds(r.demos)) else {}),
            # only where an expert or a state layout is past its first version, so that older ids stay
            **({"task_versions": moved} if (moved := self._moved_versions()) else {}),
        }

    def _moved_versions(self) -> dict[str, dict[str, str]]:
        """Per task, the expert and state versions of :func:`h2r_envs.experts.versions`, for the tasks
        where either is not ``1`` (imported demos: the state version only)."""
        from h2r_envs import experts

        out = {}
        for p in self.plans:
            v = experts.versions(p.spec.env_id)
            if self.request.source is not None or v["expert"].endswith("/1"):
                v.pop("expert")
            if v:
                out[p.spec.env_id] = v
        return out

    # --- the steps ---------------------------------------------------------------------------------
    def demos(self, plan: TaskPlan) -> tuple[DemoSet, list[int]]:
        """Record (or reuse) the task's expert demos; returns them and the seeds the expert solved."""
        t0 = time.perf_counter()
        r, source = self.request, self.request.source
        if source is None:
            demos, expert_steps = r.demo_store.record(
                plan.spec.env_id, plan.demo_seeds, cameras=plan.cameras, image_size=plan.preset.image_size,
                lighting=r.demo_lighting, env_options=r.env_options, progress=r.progress, workers=r.workers,
                action_noise=plan.preset.demo_action_noise, plan_steps=plan.preset.demo_plan_steps)
        else:
            from h2r_eval.importers import importer

            demos, _ = importer(source["format"]).import_file(
                source["path"], plan.spec.env_id, cameras=plan.cameras, image_size=plan.preset.image_size,
                store=r.demo_store, n=len(plan.demo_seeds), progress=r.progress)
            expert_steps = 0
            self.record.data["fingerprints"].setdefault("demo_source", {})[plan.spec.env_id] = dict(source)
        good = demos.successful_seeds()
        if not good:
            made_by = f"the expert of {plan.spec.env_id}" if source is None else f"{r.demos} (first {len(plan.demo_seeds)})"
            raise ConfigError(f"{made_by}: none of the demos succeeded; nothing to train on")
        if len(good) < len(plan.demo_seeds):
            hint = (" -- fewer than half: with demo_action_noise, the noise may be too large for the expert"
                    if 2 * len(good) < len(plan.demo_seeds) and plan.preset.demo_action_noise else "")
            print(f"[h2r-eval] {plan.spec.env_id}: {len(good)} of {len(plan.demo_seeds)} demos succeeded; the policy "
                  f"trains on those{hint}", file=sys.stderr, flush=True)
        self.record.count(expert_steps=expert_steps)
        self.record.data["fingerprints"].setdefault("demos", {})[plan.spec.env_id] = demos.fingerprint
        self.record.data["fingerprints"].setdefault("demo_keys", {})[plan.spec.env_id] = demos.directory.name
        self.record.time(demos_s=time.perf_counter() - t0)
        return demos, good

    def training_episodes(self, plan: TaskPlan, demos: DemoSet, seeds: list[int]) -> list[dict]:
        """The demo episodes in the form the policy reads: cached features or tokens, or raw pixels."""
        t0 = time.perf_counter()
        cache, reads = self.request.feature_cache, plan.policy_config.reads
        before = cache.frames_encoded
        if reads == "pixels":  # the encoder runs inside the policy
            episodes = [{"pixels": {c: ep.pixels[c] for c in plan.cameras}, **ep.training_labels()}
                        for ep in map(demos.episode, seeds)]
        else:
            episodes = cache.demo_features(self.encoder, demos, plan.cameras, seeds,
                                           output="tokens" if reads == "tokens" else "pooled",
                                           progress=self.request.progress)
        self.record.count(frames_encoded=cache.frames_encoded - before)
        self.record.time(features_s=time.perf_counter() - t0)
        return episodes

    def policy_dir(self, plan: TaskPlan, seed: int) -> Path:
        """Where a cell's trained policy is kept until the cell is finished (or for good: ``--save-policies``)."""
        root = Path(self.request.save_policies) if self.request.save_policies is not None else h2r_home() / "policies"
        return root / self.record.id / f"{plan.spec.task}-seed{seed}"

    def train(self, plan: TaskPlan, episodes: list[dict], seed: int, *, desc: str | None = None,
              checkpoints: bool = True) -> tuple[Actor, list[dict]]:
        """Train one policy; with ``eval_every`` (and ``checkpoints``), also evaluate it during training
        (returned checkpoints)."""
        evaluated: list[dict] = []

        def on_checkpoint(actor: Actor, epoch: int) -> None:
            result = self.evaluate(plan, actor, seed, desc=f"eval {plan.spec.task} seed {seed} epoch {epoch}")
            evaluated.append({"epoch": epoch, "success_rate": _rate(result.episodes), "episodes": result.episodes})

        every = (self.request.eval_every or periodic_every(plan.preset, plan.policy_config, episodes)) if checkpoints else None
        context = TrainContext(encoder=self.encoder, cameras=plan.cameras, progress=self.request.progress, device=self.device,
                               desc=desc or f"train {self.policy.name} {plan.spec.task} seed {seed}",
                               checkpoint_every=every, on_checkpoint=on_checkpoint if every else None)
        return self.policy.train(episodes, plan.policy_config, seed, context), evaluated

    def evaluate(self, plan: TaskPlan, actor: Actor, seed: int, *, seeds=None, finished=None, on_episode=None,
                 desc=None):
        r = self.request
        settings = EvalSettings(cameras=plan.cameras, image_size=plan.preset.image_size, lighting=r.lighting,
                                max_episode_steps=plan.preset.max_episode_steps, end_on_success=r.end_on_success,
                                n_envs=plan.preset.n_envs, env_options=dict(r.env_options), workers=r.workers)
        return evaluate(plan.spec.env_id, self.encoder, actor, plan.eval_seeds if seeds is None else seeds, settings,
                        finished=finished, on_episode=on_episode, progress=r.progress,
                        desc=desc or f"eval {plan.spec.task} seed {seed}")

    def run_cell(self, plan: TaskPlan, episodes: list[dict], demos: DemoSet, good: list[int], seed: int) -> None:
        """Train, evaluate and save one (task, training seed) cell, resuming a partial one.

        A partial cell (killed during its evaluation) keeps its finished episodes; its trained policy
        was saved before the evaluation started and is loaded instead of trained again.
        """
        policy_dir = self.policy_dir(plan, seed)
        lock = self.record.path.with_name(f".{self.record.id}.{plan.spec.task}-seed{seed}.lock")
        with file_lock(lock, "another run is training this cell"):
            self.record.refresh()  # a second run of this configuration may have finished the cell meanwhile
            if not self.record.has(plan.spec.env_id, seed):
                self._run_cell(plan, episodes, demos, good, seed, policy_dir)

    def _run_cell(self, plan: TaskPlan, episodes: list[dict], demos: DemoSet, good: list[int], seed: int,
                  policy_dir: Path) -> None:
        env_id = plan.spec.env_id
        cell = self.record.cell(env_id, seed)
        t0 = time.perf_counter()
        actor = self.kept_policy(policy_dir) if cell is not None else None
        if actor is None:
            rounds = dagger_rounds(self.request.demos)
            # the same policy as before a kill
            actor, checkpoints = (dagger.train(self, plan, demos, good, episodes, seed, rounds) if rounds
                                  else self.train(plan, episodes, seed))
            keep_policy(actor, policy_dir)
            cell = {"partial": True, "episodes": (cell or {}).get("episodes", []), "demos_used": len(good),
                    "final_train_loss": actor.losses[-1] if actor.losses else None,
                    "gradient_steps": actor.gradient_steps, "checkpoints": checkpoints,
                    "machine": self.machine()}
            self.record.add_cell(env_id, seed, cell)
            self.record.save()
        assert cell is not None  # a kept policy belongs to a recorded (partial) cell
        t1 = time.perf_counter()
        limit = self.request.eval_limit
        seeds = plan.eval_seeds if limit is None else plan.eval_seeds[:limit]
        result = self.evaluate(plan, actor, seed, seeds=seeds, finished={e["seed"]: e for e in cell["episodes"]},
                               on_episode=lambda e: self.record.add_episode(env_id, seed, e))
        t2 = time.perf_counter()
        if len(seeds) < len(plan.eval_seeds):  # a sequential look: the cell stays partial, its policy kept
            cell["episodes"] = result.episodes
            self.record.time(train_s=t1 - t0, eval_s=t2 - t1)
            self.record.save()
            return
        cell.update(success_rate=_rate(result.episodes), episodes=result.episodes,
                    timings={"train_s": round(t1 - t0, 3), "eval_s": round(t2 - t1, 3), **result.timings.as_dict()})
        cell.pop("partial")
        here = self.machine()
        if cell.get("machine") != here:  # resumed elsewhere: the evaluation ran on another machine
            cell["eval_machine"] = here
        if not cell.get("checkpoints"):
            cell.pop("checkpoints", None)
        self.record.count(eval_frames_encoded=result.frames_encoded)
        self.record.time(train_s=t1 - t0, eval_s=t2 - t1)
        self.record.save()
        self.drop_policy(plan, seed)

    def kept_policy(self, policy_dir: Path) -> Actor | None:
        """The policy a partial cell kept, or ``None`` (none kept, or a damaged one: removed, so the cell
        trains it again, with one line saying so)."""
        if not (policy_dir / CARD_FILE).is_file():
            return None
        try:
            return load_actor(policy_dir, self.encoder)
        except Exception as err:  # noqa: BLE001 -- a truncated weights file, a garbled card: whatever the loader raises
            print(f"[h2r-eval] the kept policy {policy_dir} is damaged ({type(err).__name__}: {str(err)[:120]}); "
                  "removed, training it again", file=sys.stderr, flush=True)
            shutil.rmtree(policy_dir, ignore_errors=True)
            return None

    def drop_policy(self, plan: TaskPlan, seed: int) -> None:
        """Remove a finished cell's kept policy (unless ``--save-policies`` asked to keep it)."""
        if self.request.save_policies is None:
            policy_dir = self.policy_dir(plan, seed)
            shutil.rmtree(policy_dir, ignore_errors=True)
            if policy_dir.parent.is_dir() and not any(policy_dir.parent.iterdir()):
                policy_dir.parent.rmdir()


def keep_policy(actor: Actor, policy_dir: Path) -> None:
    """Save ``actor`` to ``policy_dir`` whole or not at all: into a temp folder beside it, then renamed
    (a kill or a full disk mid-save leaves no half-written policy for a rerun to load)."""
    tmp = policy_dir.with_name(f".{policy_dir.name}.{os.getpid()}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        actor.save(tmp)
        shutil.rmtree(policy_dir, ignore_errors=True)
        os.replace(tmp, policy_dir)
    except BaseException as err:
        shutil.rmtree(tmp, ignore_errors=True)
        text = str(err)
        if (isinstance(err, OSError) and err.errno in (errno.ENOSPC, errno.EDQUOT)) or "code: 28" in text:
            raise DiskFullError(f"no space left saving the trained policy to {policy_dir}; nothing was kept: free "
                                "space, or point $H2R_HOME / --save-policies at another disk") from None
        if isinstance(err, OSError):
            raise ConfigError(f"cannot save the trained policy to {policy_dir} ({err.strerror or text}); "
                              "$H2R_HOME / --save-policies must name a writable folder") from None
        raise


def _rate(episodes: list[dict]) -> float:
    return float(np.mean([e["success"] for e in episodes])) if episodes else 0.0


def deterministic_torch() -> None:
    """Make torch refuse (warn about) nondeterministic kernels; recorded per cell (``machine``).

    On a CPU torch's kernels are deterministic already for a fixed thread count and instruction set;
    this makes the rare exception (and every CUDA one) visible instead of silent."""
    import torch

    os.environ.setdefault("CUBLAS_WORKSPACE_CONFIG", ":4096:8")  # what cuBLAS needs to be deterministic
    torch.use_deterministic_algorithms(True, warn_only=True)


def run(request: RunRequest) -> RunRecord:
    """Run (or resume) one benchmark run and return its record, already saved."""
    t_start = time.perf_counter()
    deterministic_torch()
    job = Run(request)
    seeds = request.seeds()
    if not all(job.record.has(p.spec.env_id, s) for p in job.plans for s in seeds):
        job.check_stack()
    for plan in job.plans:
        todo = [s for s in seeds if not job.record.has(plan.spec.env_id, s)]
        if not todo:
            continue
        demos, good = job.demos(plan)
        episodes = job.training_episodes(plan, demos, good)
        for seed in todo:
            job.run_cell(plan, episodes, demos, good, seed)
    job.record.data["complete"] = all(job.record.has(p.spec.env_id, s) for p in job.plans for s in seeds)
    job.record.time(total_s=time.perf_counter() - t_start)
    job.record.note_peak_rss()
    job.record.save()
    return job.record


def close_early(request: RunRequest, note: dict[str, Any]) -> RunRecord:
    """Finish a sequential run's partial cells with the episodes they have (``stopped_early``: ``note``)
    and drop their kept policies."""
    job = Run(request)
    for plan in job.plans:
        for seed in request.seeds():
            cell = job.record.cell(plan.spec.env_id, seed)
            if cell is None or not cell.get("partial"):
                continue
            cell.pop("partial")
            cell.update(success_rate=_rate(cell["episodes"]),
                        stopped_early={**note, "episodes": len(cell["episodes"]), "of": len(plan.eval_seeds)})
            job.drop_policy(plan, seed)
    job.record.data["complete"] = all(job.record.has(p.spec.env_id, s) for p in job.plans for s in request.seeds())
    job.record.save()
    return job.record
