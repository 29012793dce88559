"""The task seam: one :class:`TaskSpec` per task, registered with one call to :func:`register_task`.

A suite is a folder ``h2r_envs/<suite>/`` whose light ``tasks.py`` declares its tasks (no simulator
is imported there); ``import h2r_envs`` imports every such module, so adding a task is one new
declaration and adding a suite is one new folder. Packages outside this one add suites through the
``h2r.suites`` entry-point group (a module that calls :func:`register_task` on import).

Everything the registry and the harness know about a task comes from its spec -- there is no list
of task or suite names anywhere else. A spec with a missing or inconsistent field is refused at
registration with a :class:`~h2r_base.errors.ConfigError`; nothing falls back to a default.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_base.plugins import check_reference

ENV_ID = re.compile(r"^h2r/(?P<suite>[A-Za-z0-9]+)-(?P<task>[A-Za-z0-9]+)-v(?P<version>\d+)$")
METRIC_REDUCTIONS = ("max", "min", "sum", "last")
#: Policy families a task's protocol budgets training by (``preset_overrides[...]["training"]`` keys;
#: ``*``: every family): ``per-step`` maps an observation history to one action (CortexBench's BC),
#: ``chunked`` predicts chunks of actions (Diffusion Policy, ACT). A policy declares its family.
POLICY_FAMILIES = ("per-step", "chunked")


@dataclass(frozen=True)
class DemoDensity:
    """A named demo protocol of a task (``--demo-density NAME``): the env options it sets and how a
    table's protocol column reads it (RLBench: ``sparse`` keyframes, ``dense`` control steps)."""

    options: Mapping[str, Any]
    label: str


@dataclass(frozen=True)
class EpisodeMetric:
    """A per-episode number read from one ``info`` scalar, reported beside the success rate.

    Attributes:
        name: Key of the per-episode record (``max_coverage``).
        info_key: The ``info`` entry read at every step (``coverage``).
        reduce: How the steps combine: one of :data:`METRIC_REDUCTIONS`.
        label: Name of the mean over episodes in tables (``score``: Diffusion Policy's PushT score).
    """

    name: str
    info_key: str
    reduce: str
    label: str

    def update(self, previous: float | None, value: float) -> float:
        """The running value after one more step."""
        if previous is None or self.reduce == "last":
            return value
        if self.reduce == "max":
            return max(previous, value)
        if self.reduce == "min":
            return min(previous, value)
        return previous + value


@dataclass(frozen=True)
class TaskSpec:
    """Everything one task is, declared once next to its env code.

    Attributes:
        env_id: Gymnasium id, ``h2r/<Suite>-<Task>-v<N>``.
        suite: Lowercase suite name used on the command line (``cortexbench``); the id's suite part.
        task: The paper's task name (``Assembly``); the id's task part.
        entry_point: ``module:Class`` of the env; imported only by ``gym.make``.
        expert: ``module:Class`` of its offline expert; built as ``Class(spec)``.
        simulator: What the env wraps, for the catalogue (``MetaWorld assembly-v3``).
        cameras: Every camera the env can render.
        default_cameras: Cameras used when the caller names none (a subset of ``cameras``).
        max_episode_steps: Episode limit applied by the registry.
        instruction: The short language instruction placed in ``info["task"]``.
        subgoals: Names of the boolean ``info["subgoals"]`` entries (the paper's rubric), in order.
        assets: Files or folders whose bytes fingerprint the simulation, as ``package:relative/path``.
        metrics: Per-episode numbers beside the success rate (PushT's maximum coverage).
        preset_overrides: Per harness preset name, the preset fields that differ for this task; a
            ``training`` entry maps policy families (:data:`POLICY_FAMILIES`, or ``*``) to settings
            (``{"chunked": {"epochs": 300}}``), never policy names
            (a ``training`` entry maps policy names, or ``*``, to policy settings).
        datasets: Dataset formats whose files import into this task (``robomimic``).
        tags: Free-form labels (``metaworld``, ``benchmarking``), listed by ``h2r-eval envs --tag``.
        extended: A task beyond the paper's suite (CortexBench's BinPicking): registered, listed and tested
            like any other, but run only when named (``--tasks BinPicking``), so a bare ``--suite S`` keeps
            the paper's task list (and every result, pre-training set and table built on it).
        demo_densities: Named demo protocols (:class:`DemoDensity`) that ``--demo-density`` chooses.
        params: Suite-specific parameters the env and the expert read (a frozen dataclass).
        kwargs: Extra constructor keyword arguments fixed by the id (the task name is always passed).
    """

    env_id: str
    suite: str
    task: str
    entry_point: str
    expert: str
    simulator: str
    cameras: tuple[str, ...]
    default_cameras: tuple[str, ...]
    max_episode_steps: int
    instruction: str
    subgoals: tuple[str, ...]
    assets: tuple[str, ...]
    metrics: tuple[EpisodeMetric, ...] = ()
    preset_overrides: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    datasets: tuple[str, ...] = ()
    tags: tuple[str, ...] = ()
    extended: bool = False
    demo_densities: Mapping[str, DemoDensity] = field(default_factory=dict)
    params: Any = None
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def validate(self) -> TaskSpec:
        """Raise :class:`ConfigError` naming the first missing or inconsistent field."""
        where = f"task {self.env_id!r}"
        m = ENV_ID.match(self.env_id)
        if not m:
            raise ConfigError(f"{where}: env_id must look like h2r/<Suite>-<Task>-v<N>")
        if m["suite"].lower() != self.suite or m["task"] != self.task:
            raise ConfigError(f"{where}: suite/task must be '{m['suite'].lower()}'/'{m['task']}' "
                              f"(from the id), got '{self.suite}'/'{self.task}'")
        check_reference(self.entry_point, what=f"{where}: entry_point")
        check_reference(self.expert, what=f"{where}: expert")
        for name in ("simulator", "cameras", "default_cameras", "instruction", "subgoals", "assets"):
            if not getattr(self, name):
                raise ConfigError(f"{where}: '{name}' must not be empty")
        for name in ("cameras", "default_cameras", "subgoals", "assets", "metrics", "datasets", "tags"):
            if not isinstance(getattr(self, name), tuple):
                raise ConfigError(f"{where}: '{name}' must be a tuple")
        if not set(self.default_cameras) <= set(self.cameras):
            raise ConfigError(f"{where}: default_cameras {self.default_cameras} are not all in cameras {self.cameras}")
        if not isinstance(self.max_episode_steps, int) or self.max_episode_steps <= 0:
            raise ConfigError(f"{where}: max_episode_steps must be a positive int")
        for asset in self.assets:
            package, sep, path = asset.partition(":")
            if not sep or not package or not path:
                raise ConfigError(f"{where}: asset {asset!r} must be 'package:relative/path'")
        for metric in self.metrics:
            if metric.reduce not in METRIC_REDUCTIONS:
                raise ConfigError(f"{where}: metric {metric.name} reduce must be one of {METRIC_REDUCTIONS}")
        if "task" in self.kwargs:
            raise ConfigError(f"{where}: kwargs must not set 'task' (the registry passes the task name)")
        for preset, overrides in self.preset_overrides.items():
            unknown = sorted(set(overrides.get("training", {})) - {*POLICY_FAMILIES, "*"})
            if unknown:
                raise ConfigError(f"{where}: preset_overrides[{preset!r}]['training'] keys must be policy families "
                                  f"({', '.join(POLICY_FAMILIES)} or *), got {unknown}")
        return self

    @property
    def constructor_kwargs(self) -> dict[str, Any]:
        """The keyword arguments the registered id passes to the env class."""
        return {"task": self.task, **self.kwargs}


_SPECS: dict[str, TaskSpec] = {}


def register_task(spec: TaskSpec) -> TaskSpec:
    """Validate ``spec``, add it to the catalogue and register its id with Gymnasium.

    Raises:
        ConfigError: an invalid spec, or an id that is already registered with another spec.
    """
    import gymnasium as gym

    spec.validate()
    known = _SPECS.get(spec.env_id)
    if known is not None and known != spec:
        raise ConfigError(f"task {spec.env_id!r} is already registered (by {known.entry_point})")
    _SPECS[spec.env_id] = spec
    if spec.env_id not in gym.registry:
        gym.register(
            id=spec.env_id,
            entry_point=spec.entry_point,
            max_episode_steps=spec.max_episode_steps,
            # check_env runs over every id in the tests; the passive checker would only repeat it.
            disable_env_checker=True,
            kwargs=spec.constructor_kwargs,
        )
    return spec


def unregister_task(env_id: str) -> None:
    """Remove a task from the catalogue and Gymnasium's registry (tests that add toy tasks use it)."""
    import gymnasium as gym

    _SPECS.pop(env_id, None)
    gym.registry.pop(env_id, None)


def all_specs() -> list[TaskSpec]:
    """Every registered task, ordered by suite and then declaration."""
    return sorted(_SPECS.values(), key=lambda s: s.suite)  # stable: declaration order within a suite


def env_ids(tag: str | None = None) -> list[str]:
    """Every registered ``h2r/`` id (optionally only those tagged ``tag``), in catalogue order."""
    return [s.env_id for s in all_specs() if tag is None or tag in s.tags]


def suites() -> list[str]:
    """Every suite name, in catalogue order."""
    return list(dict.fromkeys(s.suite for s in all_specs()))


def tags() -> list[str]:
    """Every tag used by some task."""
    return sorted({t for s in _SPECS.values() for t in s.tags})


def get_spec(env_id: str) -> TaskSpec:
    """The spec of ``env_id``; raises :class:`UnknownNameError` with the closest match."""
    try:
        return _SPECS[env_id]
    except KeyError:
        raise UnknownNameError("env", env_id, _SPECS) from None


def task_spec(suite: str, task: str) -> TaskSpec:
    """The spec of one task of ``suite`` (what a suite's env class looks itself up by)."""
    return suite_specs(suite, [task])[0]


def suite_specs(suite: str, tasks: list[str] | None = None, *, extended: bool = False) -> list[TaskSpec]:
    """Specs of one suite, optionally restricted to task names (``Assembly``) or full ids.

    Without ``tasks``: the suite's paper tasks, and its :attr:`TaskSpec.extended` ones too when ``extended``;
    named tasks may be either.

    Raises:
        UnknownNameError: for an unknown suite or task.
    """
    members = [s for s in all_specs() if s.suite == suite]
    if not members:
        raise UnknownNameError("suite", suite, suites())
    if not tasks:
        return [s for s in members if extended or not s.extended]
    by_name = {s.task: s for s in members} | {s.env_id: s for s in members}
    out = []
    for t in tasks:
        if t not in by_name:
            raise UnknownNameError(f"{suite} task", t, [s.task for s in members])
        out.append(by_name[t])
    return out
