"""Reading weight files safely: no pickled code is ever executed.

``.safetensors`` files are read with safetensors; everything else with
``torch.load(weights_only=True)``, which unpickles only tensors and plain containers. Beyond those,
exactly one class is allow-listed: ``argparse.Namespace``, which MAE's pre-training script stores
under ``args`` (facebookresearch/mae ``util/misc.py::save_model``). A file that needs anything else
(a class, a function, ``os.system``) is refused with :class:`UnsafeCheckpointError`.

Integrity: where a card lists the publisher's sha256, the file must match it. Otherwise the file's
sha256 is recorded in ``$H2R_HOME/weights/sha256.json`` on first load (with a warning) and later
loads must match the recorded value.
"""

from __future__ import annotations

import argparse
import json
import pickle
import warnings
from pathlib import Path
from typing import Any

import torch

from h2r_base.errors import H2RError
from h2r_base.storage import atomic_write_json, file_sha256, h2r_home

#: The only non-container globals a checkpoint may reference.
SAFE_GLOBALS = (argparse.Namespace,)


class CheckpointError(H2RError):
    """A weight file that cannot be used: unreadable, wrong layout, wrong architecture, bad hash."""


class UnsafeCheckpointError(CheckpointError):
    """A pickle that would import or call something beyond tensors and plain containers."""


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The top-level dict of a weight file (safetensors: the flat tensor dict).

    Raises:
        CheckpointError: missing or unreadable file, or a top level that is not a dict.
        UnsafeCheckpointError: a pickle that references code.
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"weights file not found: {path}")
    if path.suffix == ".safetensors":
        from safetensors.torch import load_file

        try:
            return load_file(str(path), device="cpu")
        except Exception as err:  # noqa: BLE001  (safetensors raises its own error types)
            raise CheckpointError(f"{path}: not a readable safetensors file ({err})") from None
    try:
        with torch.serialization.safe_globals(list(SAFE_GLOBALS)):
            obj = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise UnsafeCheckpointError(
            f"{path}: refused to unpickle, the file references code beyond tensors and plain containers ({first})"
        ) from None
    except (RuntimeError, EOFError, OSError) as err:
        raise CheckpointError(f"{path}: not a readable torch checkpoint ({err})") from None
    if not isinstance(obj, dict):
        raise CheckpointError(f"{path}: top level is {type(obj).__name__}, expected a dict")
    return obj


def sha256_registry_path() -> Path:
    return h2r_home() / "weights" / "sha256.json"


def _read_registry() -> dict[str, str]:
    registry = sha256_registry_path()
    return json.loads(registry.read_text()) if registry.exists() else {}


def _record(path: Path, digest: str, known: dict[str, str]) -> None:
    known[str(path.resolve())] = digest
    atomic_write_json(sha256_registry_path(), known)


def record_sha256(path: str | Path) -> str:
    """Record the sha256 of a file this harness wrote itself (pre-training output), so later loads are
    checked against it without a first-load warning."""
    path = Path(path)
    digest = file_sha256(path)
    _record(path, digest, _read_registry())
    return digest


def verify_sha256(path: str | Path, expected: str | None, *, label: str) -> str:
    """Check ``path`` against the publisher's ``expected`` sha256, or against the first-load record if
    there is one (the caller makes that record with :func:`record_first_load` once the file loaded).

    Returns:
        The file's sha256.
    """
    path = Path(path)
    digest = file_sha256(path)
    if expected:
        if digest != expected.lower():
            raise CheckpointError(f"{path}: sha256 {digest} does not match the published {expected} for {label}")
        return digest
    known = _read_registry()
    key = str(path.resolve())
    if key in known and known[key] != digest:
        raise CheckpointError(f"{path}: sha256 {digest} differs from the {known[key]} recorded at its first load")
    return digest


def record_first_load(path: str | Path, digest: str, *, label: str) -> None:
    """Record ``digest`` as ``path``'s first-load sha256 (with a warning), unless one is recorded.

    Callers record only after the file loaded: a truncated download must not become the reference."""
    path = Path(path)
    known = _read_registry()
    if str(path.resolve()) not in known:
        warnings.warn(f"{label}: no published sha256; recorded {digest[:16]}... for {path} in "
                      f"{sha256_registry_path()}", stacklevel=3)
        _record(path, digest, known)


def load_strict(module: torch.nn.Module, state_dict: dict[str, torch.Tensor], *, source: str) -> None:
    """``load_state_dict(strict=True)`` with an error that lists every missing, unexpected or misshaped key."""
    own = module.state_dict()
    missing = sorted(set(own) - set(state_dict))
    unexpected = sorted(set(state_dict) - set(own))
    shapes = sorted(
        f"{k}: {tuple(state_dict[k].shape)} vs {tuple(own[k].shape)}"
        for k in set(own) & set(state_dict)
        if tuple(state_dict[k].shape) != tuple(own[k].shape)
    )
    if missing or unexpected or shapes:
        parts = []
        if missing:
            parts.append(f"missing keys {missing}")
        if unexpected:
            parts.append(f"unexpected keys {unexpected}")
        if shapes:
            parts.append(f"shape mismatches (file vs model) {shapes}")
        raise CheckpointError(f"{source} does not fit the architecture: " + "; ".join(parts))
    module.load_state_dict(state_dict, strict=True)
