"""Run presets: ``paper`` follows the paper's protocol, ``quick`` is CPU-sized, ``smoke`` is for tests.

A preset sizes a run (demos, frames, rollouts, seeds) and overrides policy settings by field name
(``training``, by policy name); each task may override both for its suite's protocol
(``TaskSpec.preset_overrides``, whose training budgets are by policy *family*, never by policy name),
and :meth:`Preset.for_task` applies them. What this CPU preset measured for one policy on one suite
is :data:`CALIBRATIONS`. The policies' own defaults live in their config dataclasses, once.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from h2r_base.errors import ConfigError, UnknownNameError

#: The key of ``training`` whose settings apply to every policy that has the field.
EVERY_POLICY = "*"


@dataclass(frozen=True)
class Preset:
    """How big a run is. Every field is recorded in the result file."""

    name: str
    """Preset name."""
    n_demos: int
    """Expert demos per task (seeds ``0 .. n_demos-1``)."""
    image_size: int
    """Side of the rendered frames."""
    encoder_input_size: int | None
    """Side of the encoder input (``None``: the encoder's own, 224 for the built-in ViTs)."""
    n_eval_episodes: int
    """Evaluation episodes per task and training seed."""
    max_episode_steps: int | None
    """Episode limit during evaluation (``None``: the env's own)."""
    train_seeds: tuple[int, ...]
    """Training seeds used when ``--seeds`` is not given."""
    n_envs: int
    """Evaluation envs run in lockstep."""
    training: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """Policy settings by policy name, or ``*`` for every policy with that field (``{"dp": {"epochs": 200}}``)."""
    cameras: tuple[str, ...] | None = None
    """Cameras the policy sees when ``--cameras`` is not given (``None``: the task's default cameras)."""
    demo_action_noise: float = 0.0
    """Standard deviation of Gaussian noise on the actions the expert's demos execute, in the action's
    ``[-1, 1]`` units; the demos keep the expert's own actions as labels, so they show it correcting
    states off its path (0: the plain expert)."""
    demo_plan_steps: int = 0
    """With a value > 1, each demo step also keeps the expert's noise-free plan of that many actions
    from its state, and DP / ACT learn their action chunks from those plans instead of the demo's next
    labels (with ``demo_action_noise``: corrective chunks; the expert must label any state). 0: off."""
    evaluations: int = 0
    """Evaluations during training, evenly spaced (every ``ceil(epochs / evaluations)`` epochs, the final
    policy's the last of them), on the same evaluation seeds: what R3M and CortexBench report the best
    of. The run keeps them beside the final policy's episodes, and its summary prints both numbers
    (0: the final policy alone, this harness's rule)."""
    pinned: Mapping[str, Any] = field(default_factory=dict)
    """Fields set for one run (``--preset-option``, :meth:`with_fields`): they win over every task's overrides."""
    family_training: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, compare=False)
    """The task's training budgets by policy family (set by :meth:`for_task`; not recorded: the built-in
    policies' share is merged into ``training``, a plugin's reaches it through :meth:`policy_layers`)."""

    def as_dict(self) -> dict:
        out = asdict(self)
        # left out when unset: run ids stay what they were
        for key, unset in (("cameras", None), ("pinned", {}), ("demo_action_noise", 0.0), ("demo_plan_steps", 0),
                           ("evaluations", 0)):
            if out[key] == unset:
                del out[key]
        del out["family_training"]
        return out

    @property
    def base_name(self) -> str:
        """The named preset this one derives from (``quick`` for ``quick+n_demos=100``)."""
        return self.name.split("+")[0]

    def with_fields(self, **values: Any) -> Preset:
        """This preset with ``values`` pinned: they win over each task's own overrides (``n_demos=100``
        gives every task 100 demos), and the name records them (``quick+n_demos=100``), so that a table
        or leaderboard keyed on ``quick`` never mixes such a run in.

        Raises:
            UnknownNameError: a field that cannot be pinned (with the closest that can).
            ConfigError: a value that is not a positive integer (or null, where the field allows it;
                ``demo_action_noise``: a number >= 0; ``demo_plan_steps``: an integer >= 2).
        """
        if not values:
            return self
        values = dict(values)
        for key, value in values.items():
            if key not in PINNABLE:
                raise UnknownNameError("preset option", key, PINNABLE)
            if key == "demo_action_noise":
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < float("inf"):
                    raise ConfigError(f"preset option {key} must be a number >= 0, got {value!r}")
                values[key] = float(value)
                continue
            if key == "demo_plan_steps" and not (isinstance(value, int) and not isinstance(value, bool) and value >= 2):
                raise ConfigError(f"preset option {key} must be an integer >= 2 (a plan of at least two actions), "
                                  f"got {value!r}")
            nullable = key in ("encoder_input_size", "max_episode_steps")
            if not ((isinstance(value, int) and not isinstance(value, bool) and value > 0)
                    or (value is None and nullable)):
                raise ConfigError(f"preset option {key} must be a positive integer{' or null' if nullable else ''}, "
                                  f"got {value!r}")
        pinned = {**self.pinned, **values}
        name = self.base_name + "".join(f"+{k}={v}" for k, v in sorted(pinned.items()))
        return replace(self, name=name, pinned=pinned, **values)

    def for_task(self, spec) -> Preset:
        """This preset with the task's overrides for it applied (``training`` entries merged per policy).

        Raises:
            ConfigError: an override names a field presets do not have.
        """
        from h2r_eval.policies import builtin_family

        overrides = dict(spec.preset_overrides.get(self.base_name, {}))
        unknown = sorted(set(overrides) - ({f.name for f in fields(self)} - {"name", "family_training"}))
        if unknown:
            raise ConfigError(f"{spec.env_id}: preset overrides {unknown} are not preset fields")
        family_training = {k: dict(v) for k, v in overrides.pop("training", {}).items()}
        training = {k: dict(v) for k, v in self.training.items()}
        # the built-in policies' view, as recorded in result files: preset < the task's family budget
        # < this preset's calibration for the suite
        for family, options in family_training.items():
            for policy in [EVERY_POLICY] if family == EVERY_POLICY else builtin_family(family):
                training[policy] = {**training.get(policy, {}), **options}
        for policy, options in CALIBRATIONS.get((self.base_name, spec.suite), {}).items():
            training[policy] = {**training.get(policy, {}), **options}
        return replace(self, training=training, family_training=family_training, **{**overrides, **self.pinned})

    def policy_layers(self, policy: str, family: str | None = None) -> list[tuple[Mapping[str, Any], bool]]:
        """The ``(options, strict)`` layers a policy's config takes from this preset: settings for every
        policy, the task's budget for the policy's ``family``, then those for the policy by name."""
        budget = self.family_training.get(family or "", {})
        return [(self.training.get(EVERY_POLICY, {}), False), (budget, False), (self.training.get(policy, {}), True)]


#: The fields ``--preset-option`` may set (policy settings go through ``--option``, cameras and seeds
#: through their own flags).
PINNABLE = ("n_demos", "n_eval_episodes", "image_size", "encoder_input_size", "max_episode_steps", "n_envs",
            "demo_action_noise", "demo_plan_steps", "evaluations")

PRESETS: dict[str, Preset] = {
    # CortexBench's protocol (the policies' defaults are CortexBench's BC: 100 epochs, batch 256):
    # 25 demos, 25 evaluation rollouts, 500 steps. DP / ACT: 200 epochs (PushT's protocol).
    "paper": Preset("paper", n_demos=25, image_size=224, encoder_input_size=None, n_eval_episodes=25,
                    max_episode_steps=None, train_seeds=(0, 1, 2), n_envs=8,
                    training={"dp": {"epochs": 200}, "act": {"epochs": 200}}),
    # Sized for a 2-core CPU: smaller frames and encoder input, fewer demos and rollouts.
    # DP predicts the clean chunk at 10x lerobot's learning rate: within 20 CPU epochs epsilon
    # prediction at 1e-4 does not learn a closed-loop policy even from the privileged state (0/12 on
    # dense CloseBox, where BC reaches 10/12); see DPConfig.prediction.
    # ACT at lerobot's sizes (40 M parameters) takes 1.2 s per batch-64 step on 2 cores; at width 256,
    # feed-forward 1024 and 2 + 2 encoder layers (4.3 M) 0.19 s, at 10x lerobot's learning rate.
    "quick": Preset("quick", n_demos=15, image_size=112, encoder_input_size=112, n_eval_episodes=12,
                    max_episode_steps=None, train_seeds=(0,), n_envs=12,
                    training={"dp": {"prediction": "sample", "lr": 1e-3},
                              "act": {"dim_model": 256, "dim_feedforward": 1024, "n_encoder_layers": 2,
                                      "n_vae_encoder_layers": 2, "lr": 1e-4}}),
    # R3M's evaluation (facebookresearch/r3m, evaluation/r3meval: BC_config.yaml, train_loop.py): BC of
    # an MLP (256, 256) behind a BatchNorm on the current frame's embedding and the proprioception, MSE,
    # Adam lr 1e-3, batch 32, 20,000 steps; 50 rollouts every 1,000 steps, the best of them reported;
    # 5 / 10 / 25 demos (25 here; --preset-option n_demos=5), three seeds, one camera per policy
    # (the three views averaged: run --cameras per view). Frames at the encoder's 224.
    "r3m": Preset("r3m", n_demos=25, image_size=224, encoder_input_size=None, n_eval_episodes=50,
                  max_episode_steps=None, train_seeds=(0, 1, 2), n_envs=10, evaluations=20,
                  training={"bc": {"hidden_sizes": (256, 256), "history_window": 1, "batch_size": 32,
                                   "lr": 1e-3, "steps": 20000}}),
    # CortexBench's MuJoCo evaluation (facebookresearch/eai-vc, cortexbench/mujoco_vc: the BC configs,
    # visual_imitation/train_loop.py): the `paper` preset's BC (25 demos, 100 epochs, batch 256, FLARE
    # over 3 frames, 25 rollouts), evaluated every 5 epochs and at the end on the same seeds, the highest
    # success reported.
    "cortexbench": Preset("cortexbench", n_demos=25, image_size=224, encoder_input_size=None, n_eval_episodes=25,
                          max_episode_steps=None, train_seeds=(0, 1, 2), n_envs=8, evaluations=20,
                          training={"dp": {"epochs": 200}, "act": {"epochs": 200}}),
    "smoke": Preset("smoke", n_demos=2, image_size=64, encoder_input_size=64, n_eval_episodes=2,
                    max_episode_steps=15, train_seeds=(0,), n_envs=2,
                    training={EVERY_POLICY: {"epochs": 1}, "bc": {"epochs": 2, "batch_size": 64}}),
}


#: A preset's settings for one policy on one suite, where they are that policy's own (the paper's
#: budget for the one policy it ran, or what this CPU preset measured for it) rather than the suite's
#: budget for the policy's family: ``(preset, suite) -> {policy: settings}``. A plugin policy gets
#: the family budget alone.
CALIBRATIONS: dict[tuple[str, str], dict[str, dict[str, Any]]] = {
    # the paper's RLBench protocol: Diffusion Policy, 800 epochs on keyframe demos
    ("paper", "rlbench"): {"dp": {"epochs": 800}},
    # oracle-state with DP on dense demos: 9 / 8 / 8 of 25 at 15 demos and 20 epochs (~640 steps),
    # 21 / 17 / 21 of 25 at 30 demos and 40 epochs (~3,100 steps; docs/VALIDITY.md)
    ("quick", "rlbench"): {"dp": {"epochs": 40}},
    # ACT's chunks need more training for the LEAP hand: oracle-state grasps the chicken into the bowl
    # 3/25 after 20 epochs and 10/25 after 60 (25 shared seeds; 17 min for the cell here); DP's 20
    # epochs reach 11/25 (docs/VALIDITY.md)
    ("quick", "ur5leap"): {"act": {"epochs": 60}},
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; raises :class:`UnknownNameError` with the closest match."""
    if name not in PRESETS:
        raise UnknownNameError("preset", name, PRESETS)
    return PRESETS[name]
