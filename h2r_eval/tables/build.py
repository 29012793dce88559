"""Reproducing one paper table: resolve its rows to encoders, run the cells not yet in ``results/``, collect.

Every row of a table runs on the same evaluation seeds (the preset's), so every comparison between
rows is paired. A row whose encoder has no weights is kept, with the exact path to put them at, or
run with a stand-in encoder (``--stand-in``), which every output labels. A column whose env is not
registered yet is kept as "needs <env id>" and runs once the env exists.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError
from h2r_envs.core import check_choice
from h2r_envs.specs import EpisodeMetric, get_spec
from h2r_eval.results import RESULTS_DIR, best_evaluation, finished_cells
from h2r_eval.tables.fingerprints import fingerprint_conflicts, numerics_conflicts
from h2r_eval.tables.paper import block_names, block_rows, paper_rows
from h2r_eval.tables.spec import TableSpec

SELECT = ("final", "max")


@dataclass
class Row:
    """One row of the table as it runs here."""

    label: str
    block: str | None
    card: str | None
    """The encoder card that claims this row."""
    encoder: str | None = None
    """What runs: the card, a stand-in, or ``None`` (missing weights, unsupported)."""
    stand_in: str | None = None
    status: str = ""
    """Why nothing runs ("missing: put the weights at ...", "unsupported: ..."), else empty."""


@dataclass
class Column:
    group: str
    task: str
    """The paper's task name."""
    env_id: str
    registered: bool


@dataclass
class Cell:
    """Our result for one (row, column): episodes pooled over training seeds, each with ``train_seed``."""

    status: str = ""
    episodes: list[dict[str, Any]] = field(default_factory=list)
    run_id: str | None = None
    policy: str = ""
    checkpoints: dict[str, int] = field(default_factory=dict)
    """``--select max``: the epoch chosen per training seed (``-1``: the final policy)."""
    metric: EpisodeMetric | None = None
    marked: bool = False
    """Its run's fingerprints differ from another run of the table (``--allow-mismatch``)."""


@dataclass
class TableBuild:
    """Everything a rendering needs."""

    spec: TableSpec
    preset: str
    select: str
    rows: list[Row]
    columns: list[Column]
    cells: dict[tuple[str, str | None, str], Cell]
    runs: dict[str, dict[str, Any]]
    conflicts: list[str]
    eval_every: int | None = None
    numerics: list[str] = field(default_factory=list)
    """Cells from different CPU classes or numerics settings (marked, never refused)."""

    def cell(self, row: Row, column: Column) -> Cell:
        return self.cells[(row.label, row.block, column.env_id)]


def _owners(table: str) -> dict[str, Any]:
    from encoders.cards import zoo_cards

    return {row: card for card in zoo_cards().values() for t, row in card.paper_rows if t == table}


def plan_rows(spec: TableSpec, *, rows: list[str] | None = None, stand_ins: dict[str | None, str] | None = None) -> list[Row]:
    """The table's rows (per block) with what runs for each.

    Args:
        rows: Only these row labels (default: all).
        stand_ins: Row label -> encoder (a name or a card file) run in place of a card whose weights are missing;
            key ``None`` for every such row.
    """
    import encoders

    labels, owners, stand_ins = paper_rows(spec.table), _owners(spec.table), dict(stand_ins or {})
    for label in rows or ():
        check_choice(f"row of {spec.table}", label, labels)
    for key, e in stand_ins.items():
        encoders.check_encoder(e)  # a registered name or a card file, its weights here
        if key is not None:
            check_choice(f"row of {spec.table}", key, labels)
    out = []
    blocks: list[str | None] = [*block_names(spec.table)] or [None]
    for block in blocks:
        for label in block_rows(spec.table, block) if block else labels:
            if rows and label not in rows:
                continue
            card = owners.get(label)
            row = Row(label, block, card.name if card else None)
            stand_in = stand_ins.get(label, stand_ins.get(None))
            if spec.unsupported:
                row.status = f"unsupported: {spec.unsupported}"
            elif card is None:
                row.status = "no encoder card claims this row"
            elif card.status != "ok":
                row.status = f"unsupported: {card.description}"
            elif card.weights_path.is_file():
                row.encoder = card.name
            elif stand_in:
                row.encoder, row.stand_in = stand_in, encoders.encoder_label(stand_in)
            else:
                row.status = f"missing: put the weights of {card.name} at {card.weights_path}"
            out.append(row)
    return out


def plan_columns(spec: TableSpec) -> list[Column]:
    import gymnasium as gym

    if spec.rubric:
        return [Column(task, task, r.env, r.env in gym.registry) for task, r in spec.rubric.items()]
    return [Column(g.name, task, env_id, env_id in gym.registry) for g in spec.groups for task, env_id in g.tasks.items()]


def _requests(spec: TableSpec, row: Row, columns: list[Column], preset, *, policy: str | None, groups: list[str] | None,
              results_dir: Path, eval_every: int | None, progress: bool):
    """``(RunRequest, env ids)`` per suite and policy for one row's registered columns."""
    from h2r_eval.pipeline import RunRequest

    by_name, only_groups = {g.name: g for g in spec.groups}, groups
    by_key: dict[tuple[str, str], tuple[dict[str, Any], list[str]]] = {}
    for col in columns:
        if not col.registered or (only_groups and col.group not in only_groups):
            continue
        options = spec.options(row.block, by_name.get(col.group), row.label)
        if policy and options.get("policy") != policy:
            continue
        if not options.get("policy"):
            raise ConfigError(f"table spec {spec.path}: no policy for group {col.group}")
        key = (get_spec(col.env_id).suite, json.dumps(options, sort_keys=True))
        by_key.setdefault(key, (options, []))[1].append(col.env_id)
    out = []
    assert row.encoder is not None  # rows that run something
    for (suite, _), (options, env_ids) in by_key.items():
        out.append((RunRequest(
            encoder=row.encoder, suite=suite, policy=options["policy"], preset=preset, tasks=env_ids,
            lighting=options.get("lighting", "default"), demo_lighting=options.get("demo_lighting", "default"),
            env_options=dict(options.get("env_options", {})), policy_options=dict(options.get("policy_options", {})),
            eval_every=eval_every, results_dir=results_dir, progress=progress), env_ids))
    return out


def collect_cell(run: dict[str, Any], env_id: str, select: str) -> Cell:
    """Episodes of one task of a run, pooled over its finished training seeds (``select``: final or max)."""
    metrics = get_spec(env_id).metrics
    cell = Cell(run_id=run["run_id"], policy=run["config"]["policy"], metric=metrics[0] if metrics else None)
    for seed, data in sorted(finished_cells(run, env_id).items(), key=lambda kv: int(kv[0])):
        epoch, episodes = (-1, data["episodes"]) if select == "final" else best_evaluation(data, cell.metric.name if cell.metric else None)
        cell.checkpoints[seed] = epoch
        cell.episodes += [{**e, "train_seed": int(seed)} for e in episodes]
    if not cell.episodes:
        cell.status = "not run"
    return cell


def build_table(spec: TableSpec, *, preset: str | None = None, rows: list[str] | None = None,
                policy: str | None = None, groups: list[str] | None = None,
                stand_ins: dict[str | None, str] | None = None,
                results_dir: Path = RESULTS_DIR, select: str = "final", eval_every: int = 10, run_missing: bool = True,
                allow_mismatch: bool = False, progress: bool = True, execute=None) -> TableBuild:
    """Resolve, run (unless ``run_missing=False``) and collect every cell of ``spec``.

    ``rows``, ``policy`` and ``groups`` (column groups) restrict what runs; the rest is shown as it is.
    ``execute(request) -> RunRecord`` runs a missing run (default :func:`h2r_eval.pipeline.run`; the
    CLI's ``--executor ray`` passes the Ray executor).

    Raises:
        ConfigError: runs with different fingerprints, unless ``allow_mismatch`` (then marked).
    """
    from h2r_eval.pipeline import Run, run
    from h2r_eval.presets import get_preset

    check_choice("select", select, SELECT)
    execute = execute or run
    preset_obj = get_preset(preset or spec.preset)
    plan, columns = plan_rows(spec, rows=rows, stand_ins=stand_ins), plan_columns(spec)
    for g in groups or ():
        check_choice(f"column group of {spec.table}", g, list(dict.fromkeys(c.group for c in columns)))
    cells: dict[tuple[str, str | None, str], Cell] = {}
    runs: dict[str, dict[str, Any]] = {}
    for row in plan:
        for col in columns:
            status = row.status or ("" if col.registered else f"needs {col.env_id}")
            cells[(row.label, row.block, col.env_id)] = Cell(status=status or "not run")
        if row.encoder is None:
            continue
        for request, env_ids in _requests(spec, row, columns, preset_obj, policy=policy, groups=groups,
                                          results_dir=results_dir,
                                          eval_every=eval_every if select == "max" else None, progress=progress):
            record = execute(request) if run_missing else Run(request).record
            runs[record.id] = record.data
            for env_id in env_ids:
                cells[(row.label, row.block, env_id)] = collect_cell(record.data, env_id, select)
    conflicts, marked = fingerprint_conflicts(list(runs.values()))
    if conflicts and not allow_mismatch:
        raise ConfigError(f"table {spec.table} would mix runs with different fingerprints ({conflicts[0]}"
                          f"{f'; and {len(conflicts) - 1} more' if len(conflicts) > 1 else ''}); rerun them with "
                          "one stack, or pass --allow-mismatch to show them marked")
    numerics, numerics_marked = numerics_conflicts(list(runs.values()))
    for c in cells.values():
        c.marked = c.run_id in marked or c.run_id in numerics_marked
    return TableBuild(spec, preset_obj.name, select, plan, columns, cells, runs, conflicts,
                      eval_every if select == "max" else None, numerics)
