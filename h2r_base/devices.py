"""Where the networks run: ``--device cpu|cuda|auto``, shared by the encoders, the policies and pre-training."""

from __future__ import annotations

import os

from h2r_base.errors import ConfigError

DEVICES = ("auto", "cpu", "cuda")
#: The variable that carries ``--device`` to every process ``h2r-eval`` starts (env workers, Ray cells).
ENV_VAR = "H2R_DEVICE"


def resolve_device(device: str | None) -> str:
    """``None``: ``$H2R_DEVICE``, else ``auto``. ``auto`` -> ``cuda`` when torch sees a CUDA device, else ``cpu``; ``cuda`` without one is
    a one-line :class:`ConfigError`."""
    import torch

    device = device or os.environ.get(ENV_VAR) or "auto"
    if device not in DEVICES:
        raise ConfigError(f"--device {device!r}: choose one of {', '.join(DEVICES)}")
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda: torch sees no CUDA device (use --device cpu, or auto)")
    return device


def device_name(device: str) -> str:
    """What a cell records: ``cpu`` or ``cuda:<the GPU's name>``."""
    if device != "cuda":
        return device
    import torch

    return f"cuda:{torch.cuda.get_device_name(torch.cuda.current_device())}"
