"""Numerics modes: how the CPU kernels of the encoders, policies and pre-training are chosen.

``native`` (the default) lets torch, oneDNN and MKL pick the fastest code path for the CPU they find.
``portable`` pins every choice that a library lets a user pin, to the code path that every x86-64
CPU of the AVX2 class, Intel or AMD, can run the same way:

* torch's own vectorised kernels at AVX2 (``ATEN_CPU_CAPABILITY=avx2``; an AVX-512 CPU would use
  its AVX-512 kernels otherwise);
* oneDNN off (``torch.backends.mkldnn.enabled = False``): its JIT-compiled convolutions block their
  loops by the CPU's cache sizes, which no setting pins, so the patch-embedding convolution runs as
  torch's own unfold + matrix product instead; ``ONEDNN_MAX_CPU_ISA=AVX2`` for anything still using it;
* MKL's conditional numerical reproducibility on its ``COMPATIBLE`` branch (``MKL_CBWR``): the only
  branch MKL runs the same on Intel and non-Intel CPUs (its ``AVX2`` branch is Intel-only and falls
  back to ``AUTO`` on AMD), with deterministic reductions and static scheduling;
  ``MKL_DYNAMIC=FALSE``, ``OMP_DYNAMIC=FALSE`` so the thread count does not adapt to the load.

The thread count and torch's deterministic algorithms are pinned in both modes (``h2r-eval`` sets
both); a cell's ``machine`` record names the mode and what took effect (:func:`effective`). The
environment must be set before torch runs its first operation, so ``h2r-eval`` selects the mode
before it imports torch (:func:`select`), and every process it starts inherits it.
"""

from __future__ import annotations

import ctypes
import os
from functools import cache
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError

#: The variable that carries the mode to every process ``h2r-eval`` starts.
ENV_VAR = "H2R_NUMERICS"
MODES = ("native", "portable")
DEFAULT = "native"

#: What ``portable`` sets in the environment before torch is imported.
PORTABLE_ENV = {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_CBWR": "COMPATIBLE",
                "MKL_DYNAMIC": "FALSE", "OMP_DYNAMIC": "FALSE"}

#: MKL's named branches (``mkl_cbwr_get``'s values).
_MKL_BRANCHES = {0: "OFF", 1: "OFF", 2: "AUTO", 3: "COMPATIBLE", 4: "SSE2", 6: "SSSE3", 7: "SSE4_1", 8: "SSE4_2",
                 9: "AVX", 10: "AVX2", 12: "AVX512", 14: "AVX512_E1"}
_MKL_COMPATIBLE, _MKL_CBWR_BRANCH = 3, 1


def mode() -> str:
    """The mode in force in this process (``$H2R_NUMERICS``, default ``native``)."""
    value = os.environ.get(ENV_VAR, DEFAULT) or DEFAULT
    if value not in MODES:
        raise ConfigError(f"{ENV_VAR}={value!r}: the numerics mode must be one of {', '.join(MODES)}")
    return value


def select(name: str | None) -> str:
    """Put mode ``name`` (``None``: keep ``$H2R_NUMERICS``) in the environment; call before torch is imported."""
    if name is not None:
        if name not in MODES:
            raise ConfigError(f"--numerics {name!r}: choose one of {', '.join(MODES)}")
        os.environ[ENV_VAR] = name
    chosen = mode()
    if chosen == "portable":
        os.environ.update(PORTABLE_ENV)
    return chosen


@cache
def _mkl():
    try:
        import torch

        lib = ctypes.CDLL(str(Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"))
        get, put = lib.mkl_serv_cbwr_get, lib.mkl_serv_cbwr_set
    except (OSError, AttributeError):  # another BLAS, or MKL's service symbols not exported
        return None
    get.restype, get.argtypes = ctypes.c_int, [ctypes.c_int]
    put.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
    return get, put


def mkl_branch() -> str:
    """MKL's code branch in force (``OFF``: CNR not in use; ``n/a``: torch without MKL)."""
    fns = _mkl()
    if fns is None:
        return "n/a"
    value = fns[0](_MKL_CBWR_BRANCH)
    return _MKL_BRANCHES.get(value, str(value))


def apply() -> str:
    """Make this process's torch follow the mode (after torch is imported, before it computes).

    ``portable`` turns oneDNN off and, where MKL was not started with ``MKL_CBWR`` (an embedding
    process that imported torch first), asks MKL for its ``COMPATIBLE`` branch; what could not be
    pinned shows in :func:`effective` and so in the cell's numerics class."""
    import torch

    chosen = mode()
    if chosen == "portable":
        torch.backends.mkldnn.enabled = False
        fns = _mkl()
        if fns is not None and mkl_branch() != "COMPATIBLE":
            fns[1](_MKL_COMPATIBLE)  # refused (MKL_CBWR_ERR_MODE_CHANGE_FAILURE) once MKL has computed
    return chosen


def effective() -> dict[str, Any]:
    """What took effect in this process, for the cell's ``machine`` record.

    ``numerics`` is ``portable`` only if every pin held: torch's kernels at AVX2 or below, oneDNN off
    and MKL on its COMPATIBLE branch (or no MKL); otherwise ``native``, or ``portable (partial)``
    when the mode was asked for but a pin did not take."""
    import torch

    capability = torch.backends.cpu.get_cpu_capability()
    branch = mkl_branch()
    onednn = torch.backends.mkldnn.is_available() and torch.backends.mkldnn.enabled
    held = capability in ("AVX2", "DEFAULT", "NO AVX") and not onednn and branch in ("COMPATIBLE", "n/a")
    label = "portable" if held else ("portable (partial)" if mode() == "portable" else "native")
    return {"numerics": label, "mkl_branch": branch, "onednn": onednn}
