"""The main job: demos -> features -> policy -> seeded evaluation -> result file (DESIGN.md section 6)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from h2r_eval.data import DemoStore
from h2r_eval.features import FeatureCache
from h2r_eval.policies import check_policy
from h2r_eval.presets import Preset
from h2r_eval.results import RESULTS_DIR, RunRecord, asset_hash, package_versions
from h2r_eval.rollout import eval_seeds, evaluate
from h2r_envs.core import LIGHTING_MODES, check_choice
from h2r_envs.errors import ConfigError
from h2r_envs.specs import TaskSpec, suite_specs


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
    end_on_success: bool = True
    checkpoint: str | None = None
    mode: str = "frozen"
    inputs: str = "pooled"
    temporal_ensemble: float | None = None
    save_policies: Path | None = None
    results_dir: Path = RESULTS_DIR
    demo_store: DemoStore = field(default_factory=DemoStore)
    feature_cache: FeatureCache = field(default_factory=FeatureCache)
    progress: bool = True

    def specs(self) -> list[TaskSpec]:
        return suite_specs(self.suite, self.tasks)

    def validate(self) -> None:
        """Check every name before any work starts (raises with the valid choices)."""
        import encoders

        check_policy(self.policy)
        check_choice("lighting", self.lighting, LIGHTING_MODES)
        if self.encoder not in encoders.names():
            from h2r_envs.errors import UnknownNameError

            raise UnknownNameError("encoder", self.encoder, encoders.names())
        for spec in self.specs():
            for cam in self.cameras or ():
                check_choice(f"camera of {spec.env_id}", cam, spec.cameras)
        seeds = self.seeds()
        if not seeds or any(s < 0 for s in seeds):
            raise ConfigError(f"training seeds must be non-negative integers, got {list(seeds)}")
        if self.policy == "bc":
            if (self.mode, self.inputs, self.temporal_ensemble) != ("frozen", "pooled", None):
                raise ConfigError("--mode, --inputs and --temporal-ensemble apply to --policy dp | act, not bc")
        else:
            self.chunked_config()

    def chunked_config(self):
        """The DP / ACT settings of this run (validated)."""
        from h2r_eval.policies.chunked import ChunkedConfig

        return ChunkedConfig(self.policy, epochs=self.preset.for_suite(self.suite).chunked_epochs, mode=self.mode, inputs=self.inputs,
                             act_temporal_ensemble=self.temporal_ensemble).validate()

    def seeds(self) -> tuple[int, ...]:
        return tuple(self.train_seeds) if self.train_seeds else self.preset.train_seeds


def run(request: RunRequest) -> RunRecord:
    """Run (or resume) one benchmark run and return its record, already saved."""
    import encoders

    from h2r_eval.policies.bc import BCActor, BCConfig, train_bc

    request.validate()
    t_start = time.perf_counter()
    preset = request.preset.for_suite(request.suite)
    specs = request.specs()
    encoder = encoders.make(request.encoder, request.checkpoint, input_size=preset.encoder_input_size)
    seeds = request.seeds()
    config: dict[str, Any] = {
        "encoder": request.encoder,
        "encoder_fingerprint": encoder.fingerprint,
        "suite": request.suite,
        "policy": request.policy,
        "preset": preset.name,
        "preset_settings": preset.as_dict(),
        "tasks": [s.env_id for s in specs],
        "train_seeds": list(seeds),
        "cameras": {s.env_id: list(request.cameras or s.default_cameras) for s in specs},
        "lighting": request.lighting,
        "end_on_success": request.end_on_success,
        "eval_seeds": eval_seeds(preset.n_eval_episodes),
        "demo_seeds": list(range(preset.n_demos)),
        "checkpoint_rule": "final",
        "augmentation": "none",
    }
    chunked = None
    if request.policy != "bc":
        from dataclasses import asdict

        chunked = request.chunked_config()
        config["policy_settings"] = asdict(chunked)
        if chunked.mode == "finetune" and not encoder.needs_pixels:
            raise ConfigError(f"{request.encoder} reads no pixels and cannot be fine-tuned")
    record = RunRecord(config, request.results_dir)
    record.data["fingerprints"].update(
        packages=package_versions(), assets={request.suite: asset_hash(request.suite)}, encoder=encoder.describe()
    )
    bc_config = BCConfig(epochs=preset.epochs, batch_size=preset.batch_size)
    for spec in specs:
        env_id = spec.env_id
        todo = [s for s in seeds if not record.has(env_id, s)]
        if not todo:
            continue
        cameras = tuple(config["cameras"][env_id])
        t0 = time.perf_counter()
        demos, expert_steps = request.demo_store.record(
            env_id, config["demo_seeds"], cameras=cameras, image_size=preset.image_size, progress=request.progress
        )
        good = demos.successful_seeds()
        if not good:
            raise ConfigError(f"the expert of {env_id} succeeded on none of the demo seeds")
        record.count(expert_steps=expert_steps)
        record.data["fingerprints"].setdefault("demos", {})[env_id] = demos.fingerprint
        t1 = time.perf_counter()
        before = request.feature_cache.frames_encoded
        if chunked is not None and chunked.mode == "finetune":  # the encoder runs inside the policy
            episodes = [{"pixels": {c: ep.pixels[c] for c in cameras}, "agent_pos": ep.agent_pos,
                         "actions": ep.actions} for ep in map(demos.episode, good)]
        else:
            output = "tokens" if chunked is not None and chunked.inputs == "tokens" else "pooled"
            episodes = request.feature_cache.demo_features(encoder, demos, cameras, good, output=output,
                                                           progress=request.progress)
        record.count(frames_encoded=request.feature_cache.frames_encoded - before)
        t2 = time.perf_counter()
        record.time(demos_s=t1 - t0, features_s=t2 - t1)
        for seed in todo:
            t3 = time.perf_counter()
            desc = f"train {request.policy} {spec.task} seed {seed}"
            if request.policy == "bc":
                policy, losses = train_bc(episodes, bc_config, seed=seed, progress=request.progress, desc=desc)
                actor = BCActor(policy, bc_config.history_window)
            else:
                from h2r_eval.policies.chunked import train_chunked

                actor, losses = train_chunked(episodes, chunked, seed=seed, encoder=encoder, cameras=cameras,
                                              progress=request.progress, desc=desc)
                if request.save_policies is not None:
                    actor.save(Path(request.save_policies) / record.id / f"{spec.task}-seed{seed}")
            t4 = time.perf_counter()
            outcomes, timings, eval_frames = evaluate(
                env_id, encoder, actor, config["eval_seeds"],
                cameras=cameras, image_size=preset.image_size, lighting=request.lighting,
                max_episode_steps=preset.max_episode_steps, end_on_success=request.end_on_success,
                n_envs=preset.n_envs, progress=request.progress, desc=f"eval {spec.task} seed {seed}",
            )
            t5 = time.perf_counter()
            record.add_cell(env_id, seed, {
                "demos_used": len(good),
                "final_train_loss": losses[-1] if losses else None,
                "success_rate": float(np.mean([e["success"] for e in outcomes])),
                "episodes": outcomes,
                "timings": {"train_s": round(t4 - t3, 3), "eval_s": round(t5 - t4, 3), **timings.as_dict()},
            })
            record.count(eval_frames_encoded=eval_frames)
            record.time(train_s=t4 - t3, eval_s=t5 - t4)
            record.save()
    record.data["complete"] = all(record.has(s.env_id, seed) for s in specs for seed in seeds)
    record.time(total_s=time.perf_counter() - t_start)
    record.save()
    return record
