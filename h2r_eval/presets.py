"""Run presets: ``paper`` follows the paper's protocol, ``quick`` is CPU-sized, ``smoke`` is for tests."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

from h2r_envs.errors import UnknownNameError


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
    epochs: int
    """BC epochs."""
    batch_size: int
    """BC batch size."""
    n_eval_episodes: int
    """Evaluation episodes per task and training seed."""
    max_episode_steps: int | None
    """Episode limit during evaluation (``None``: the env's own)."""
    train_seeds: tuple[int, ...]
    """Training seeds used when ``--seeds`` is not given."""
    n_envs: int
    """Evaluation envs run in lockstep."""
    chunked_epochs: int = 20
    """Diffusion Policy / ACT epochs (on frozen features)."""
    suite_overrides: dict = field(default_factory=dict)
    """Per suite, fields that differ from the above (the paper's protocol differs per suite)."""

    def as_dict(self) -> dict:
        return asdict(self)

    def for_suite(self, suite: str) -> "Preset":
        """This preset with ``suite``'s overrides applied (and none left to apply)."""
        return replace(self, suite_overrides={}, **self.suite_overrides.get(suite, {}))


PRESETS: dict[str, Preset] = {
    # CortexBench protocol: 25 demos, BC 100 epochs, batch 256, 25 evaluation rollouts, 500 steps.
    "paper": Preset("paper", n_demos=25, image_size=224, encoder_input_size=None, epochs=100, batch_size=256,
                    n_eval_episodes=25, max_episode_steps=None, train_seeds=(0, 1, 2), n_envs=8,
                    chunked_epochs=200,
                    # Robomimic: BC 200 epochs, 200 rollouts (the paper's numbers are multiples of 0.5%),
                    # robomimic's 200 proficient-human demos per task and its 84x84 frames.
                    suite_overrides={"robomimic": {"epochs": 200, "n_eval_episodes": 200, "n_demos": 200,
                                                   "image_size": 84}}),
    # Sized for a 2-core CPU: smaller frames and encoder input, fewer demos and rollouts.
    "quick": Preset("quick", n_demos=15, image_size=112, encoder_input_size=112, epochs=100, batch_size=256,
                    n_eval_episodes=12, max_episode_steps=None, train_seeds=(0,), n_envs=12,
                    suite_overrides={"robomimic": {"image_size": 84, "encoder_input_size": 112}}),
    "smoke": Preset("smoke", n_demos=2, image_size=64, encoder_input_size=64, epochs=2, batch_size=64,
                    n_eval_episodes=2, max_episode_steps=15, train_seeds=(0,), n_envs=2, chunked_epochs=1),
}


def get_preset(name: str) -> Preset:
    """The preset called ``name``; raises :class:`UnknownNameError` with the closest match."""
    if name not in PRESETS:
        raise UnknownNameError("preset", name, PRESETS)
    return PRESETS[name]
