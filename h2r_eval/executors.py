"""Executors: where the cells of a run are computed.

* ``local`` (default): :func:`h2r_eval.pipeline.run` in this process, one cell after another, every
  finished evaluation episode saved at once (a killed run resumes episode by episode).
* ``ray``: every (task, training seed) cell the result file does not hold yet becomes one Ray task
  with the resources it declares (``cpus_per_cell`` CPUs, torch capped to them; ``gpus_per_cell``
  GPUs, by default one when the cluster has any). The task runs the same pipeline on that one cell
  in the worker -- demos, encoder outputs, training, evaluation, from the worker's demo store and
  feature cache -- and returns the cell; this process writes it into the same result file the local
  executor writes and saves after each. Finished cells are skipped on a rerun; a cell whose task
  died is retried once by Ray, and a cell left partial by a killed local run is computed again from
  the start (its episodes are the same: training and evaluation are seeded). With the same thread
  count per cell, per-episode outcomes equal the local executor's.

``address``: ``None`` starts a local cluster for the call (all of this machine's cores unless
``num_cpus``), ``auto`` joins the cluster ``ray start`` made on this machine, ``HOST:PORT`` another one.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from encoders.cards import CARDS_ENV
from h2r_base.devices import ENV_VAR as DEVICE_ENV
from h2r_base.errors import ConfigError, UnknownNameError
from h2r_eval import numerics
from h2r_eval.pipeline import RunRequest, deterministic_torch, run
from h2r_eval.results import RunRecord

#: The executors ``--executor`` names, by name.
EXECUTORS: dict[str, Callable[..., RunRecord]] = {}


def register_executor(name: str):
    def add(fn):
        EXECUTORS[name] = fn
        return fn
    return add


def get_executor(name: str) -> Callable[..., RunRecord]:
    """The executor called ``name``; raises :class:`UnknownNameError` with the closest match."""
    if name not in EXECUTORS:
        raise UnknownNameError("executor", name, EXECUTORS)
    return EXECUTORS[name]


def check_options(executor: str, options: dict[str, Any]) -> None:
    """Refuse the ray executor's options (``address``, ``cpus_per_cell``, ``gpus_per_cell``) for another executor."""
    given = [f"--{k.replace('_', '-')}" for k, v in options.items() if v is not None]
    if executor != "ray" and given:
        raise ConfigError(f"{', '.join(given)} apply to --executor ray (this run's executor: {executor})")


@register_executor("local")
def run_local(request: RunRequest, **options: Any) -> RunRecord:
    """The run in this process (:func:`h2r_eval.pipeline.run`); the ray executor's options must be unset."""
    check_options("local", options)
    return run(request)


def compute_cell(request: RunRequest, env_id: str, seed: int, threads: int | None = None) -> dict[str, Any]:
    """One cell of ``request`` computed on its own, in a scratch results folder.

    Returns ``{"cell", "fingerprints", "counters", "timings", "peak_rss_mib"}``: what
    :func:`merge_cell` writes into the run's record. The numbers equal those of the same cell in a
    whole run (a cell depends on its task, seed and the run's settings only).
    """
    import torch

    if threads is not None:
        torch.set_num_threads(threads)
    numerics.apply()
    scratch = Path(tempfile.mkdtemp(prefix="h2r-cell-"))
    try:
        sub = dataclasses.replace(request, tasks=[env_id], train_seeds=(seed,), results_dir=scratch, progress=False)
        data = run(sub).data
        return {"cell": data["results"][env_id][str(seed)],
                "fingerprints": {k: v[env_id] for k, v in data["fingerprints"].items()
                                 if k in ("demos", "demo_keys", "demo_source") and env_id in v},
                "counters": dict(data["counters"]), "timings": dict(data["timings"]),
                "peak_rss_mib": data.get("resources", {}).get("peak_rss_mib", 0.0)}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def merge_cell(record: RunRecord, env_id: str, seed: int, out: dict[str, Any]) -> None:
    """Write a :func:`compute_cell` result into the run's record (cell, fingerprints, counters, timings)."""
    record.add_cell(env_id, seed, out["cell"])
    for what, value in out["fingerprints"].items():
        record.data["fingerprints"].setdefault(what, {})[env_id] = value
    record.count(**{k: v for k, v in out["counters"].items() if k != "eval_episodes"},
                 eval_episodes=len(out["cell"]["episodes"]))
    record.time(**{k: v for k, v in out["timings"].items() if k != "total_s"})
    res = record.data.setdefault("resources", {})
    res["peak_rss_mib"] = round(max(res.get("peak_rss_mib", 0.0), out["peak_rss_mib"]), 1)


@register_executor("ray")
def run_ray(request: RunRequest, *, address: str | None = None, cpus_per_cell: int | None = None,
            gpus_per_cell: float | None = None, num_cpus: int | None = None, log=print) -> RunRecord:
    """The run's missing cells as Ray tasks; see the module docstring.

    Args:
        address: ``None`` (a local cluster for this call), ``auto`` or ``HOST:PORT``.
        cpus_per_cell: CPUs each cell declares and torch's thread count in it (default: this
            process's torch threads, so the numbers match a local run here).
        gpus_per_cell: GPUs each cell declares (default: 1 when the cluster has a GPU, else 0).
        num_cpus: CPUs of a local cluster started here (default: all).
    """
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor ray needs the ray package (pinned in the project's dependencies): "
                          "make install, or pip install 'ray==2.61.0'") from None
    import torch

    from h2r_eval.pipeline import Run

    t_start = time.perf_counter()
    deterministic_torch()
    job = Run(request)  # validates the request, makes (or loads) the result file
    seeds = request.seeds()
    todo = [(p.spec.env_id, s) for p in job.plans for s in seeds if not job.record.has(p.spec.env_id, s)]
    if todo:
        job.check_stack()
    started_here = False
    if todo and not ray.is_initialized():
        passed = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "H2R_HOME", CARDS_ENV, DEVICE_ENV, numerics.ENV_VAR,
                  *numerics.PORTABLE_ENV)
        env_vars = {k: os.environ[k] for k in passed if k in os.environ}  # a cluster started elsewhere too
        try:
            if address is None:
                ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False,
                         runtime_env={"env_vars": env_vars})
            else:
                ray.init(address=address, log_to_driver=False, runtime_env={"env_vars": env_vars})
        except ConnectionError as err:
            raise ConfigError(f"no Ray cluster at {address!r} ({err}); start one with `ray start --head` or "
                              "leave --address out for a local one") from None
        started_here = True
    try:
        if todo:
            cpus = int(cpus_per_cell or torch.get_num_threads())
            gpus = gpus_per_cell if gpus_per_cell is not None else (1 if ray.cluster_resources().get("GPU", 0) else 0)
            available = ray.cluster_resources().get("CPU", 0)
            if cpus > available:
                raise ConfigError(f"each cell asks for {cpus} CPUs but the Ray cluster has {available:g}; "
                                  "pass --cpus-per-cell")
            # a cell runs its envs in at most as many worker processes as the CPUs it declared
            request = dataclasses.replace(request, workers=max(1, min(request.workers, cpus)))
            task = ray.remote(compute_cell).options(num_cpus=cpus, num_gpus=gpus, max_retries=1)
            pending = {task.remote(request, env_id, seed, cpus): (env_id, seed) for env_id, seed in todo}
            log(f"[h2r-eval] ray: {len(pending)} cells, {cpus} CPUs and {gpus:g} GPUs each, on a cluster of "
                f"{available:g} CPUs")
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                env_id, seed = pending.pop(ready[0])
                merge_cell(job.record, env_id, seed, ray.get(ready[0]))
                job.record.save()
                log(f"[h2r-eval] ray: {env_id} seed {seed} done ({len(pending)} left)")
    finally:
        if started_here:
            ray.shutdown()
    job.record.data["complete"] = all(job.record.has(p.spec.env_id, s) for p in job.plans for s in seeds)
    job.record.time(total_s=time.perf_counter() - t_start)
    job.record.save()
    return job.record
