"""A collected table turned into numbers: per cell our value, its interval and the paper's; per pair of
rows a delta with a paired test; per row group means and the IQM across tasks.

Units follow the paper's table: percent (success rate; PushT: Diffusion Policy's score, the mean of
the maximum coverage, x100), a fraction, or counts out of the trials. Paired tests pair episodes by
(training seed, evaluation seed): every row runs the same evaluation seeds, and training seeds are
pooled (each training seed's episodes pair with the same training seed's of the other row).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from h2r_eval.stats import (
    DEFAULT_DISCORDANCE,
    MDE_ALPHA,
    MDE_POWER,
    bootstrap_mean_interval,
    iqm,
    paired_test,
    paired_values,
    stratified_bootstrap,
    wilson_interval,
)
from h2r_eval.tables.build import Cell, Row, TableBuild
from h2r_eval.tables.paper import block_rows


@dataclass
class Value:
    """One number with its 95% interval, in the table's unit (``None`` where nothing ran)."""

    point: float | None = None
    low: float | None = None
    high: float | None = None
    n: int = 0
    k: int | None = None
    """Successes, for counts."""


@dataclass
class CellView:
    ours: Value
    paper: float | None
    status: str
    marked: bool = False


@dataclass
class RowView:
    row: Row
    cells: dict[str, CellView]
    """By env id."""
    aggregates: dict[str, Value] = field(default_factory=dict)
    """Group name (groups of several tasks) or ``IQM`` -> value over the row's tasks."""


@dataclass
class DeltaView:
    a: str
    b: str
    block: str | None
    cells: dict[str, Any]
    """By env id: a PairedResult (or ``None``)."""
    paper: dict[str, float | None] = field(default_factory=dict)
    """By env id: the paper's B - A in the table's unit (``None`` where it has no number)."""


@dataclass
class TableView:
    build: TableBuild
    unit: str
    rows: list[RowView]
    deltas: list[DeltaView]
    tests: list[str]


def unit_of(build: TableBuild) -> str:
    return build.spec.paper.get("unit", "percent")


def _scale(unit: str) -> float:
    return 1.0 if unit == "fraction" else 100.0


def cell_value(cell: Cell, unit: str, subgoal: str | None = None) -> Value:
    """Our value of a cell: success (or ``subgoal`` reached) with Wilson, or the score with a bootstrap."""
    eps = cell.episodes
    if not eps:
        return Value()
    if subgoal is None and cell.metric is not None:
        scores = [e[cell.metric.name] for e in eps]
        lo, hi = bootstrap_mean_interval(scores)
        return Value(100 * float(np.mean(scores)), 100 * lo, 100 * hi, len(eps))
    hits = [bool(e["success"] if subgoal in (None, "is_success") else e["subgoals"].get(subgoal, False)) for e in eps]
    k, n = sum(hits), len(hits)
    lo, hi = wilson_interval(k, n)
    s = _scale(unit)
    return Value(s * k / n, s * lo, s * hi, n, k)


def paired_cells(a: Cell, b: Cell, subgoal: str | None = None):
    """The paired test of two cells on the episodes they share, by (training seed, evaluation seed)."""
    key = lambda e: (e["train_seed"], e["seed"])
    by_metric = subgoal is None and a.metric is not None

    def hit(e):
        return bool(e["success"] if subgoal in (None, "is_success") else e["subgoals"].get(subgoal, False))

    va, vb = paired_values({key(e): e for e in a.episodes}, {key(e): e for e in b.episodes},
                           metric=a.metric.name if by_metric and a.metric is not None else None, hit=hit)
    return paired_test(va, vb, by_metric=by_metric) if va else None


def _aggregates(build: TableBuild, row: Row) -> dict[str, Value]:
    """Group means (groups of several tasks) and the IQM over the row's tasks, success rates, stratified bootstrap."""
    per_group: dict[str, list[list[float]]] = {}
    for col in build.columns:
        cell = build.cell(row, col)
        if cell.episodes:
            per_group.setdefault(col.group, []).append([float(e["success"]) for e in cell.episodes])
    out = {}
    s = _scale(unit_of(build))
    for group, tasks in per_group.items():
        if len([c for c in build.columns if c.group == group]) > 1:
            point, lo, hi = stratified_bootstrap(tasks, np.mean)
            out[group] = Value(s * point, s * lo, s * hi, sum(map(len, tasks)))
    everything = [t for tasks in per_group.values() for t in tasks]
    if len(everything) > 1:
        point, lo, hi = stratified_bootstrap(everything, iqm)
        out["IQM"] = Value(s * point, s * lo, s * hi, sum(map(len, everything)))
    return out


def _difference(a: float | None, b: float | None) -> float | None:
    """``b - a``, or ``None`` when either is missing."""
    return b - a if a is not None and b is not None else None


def summarise(build: TableBuild) -> TableView:
    """Every number the renderers print (see the module docstring)."""
    unit = unit_of(build)
    spec = build.spec
    rows = []
    for row in build.rows:
        paper = block_rows(spec.table, row.block) if "columns" in spec.paper else {}
        cells = {}
        for col in build.columns:
            cell = build.cell(row, col)
            cells[col.env_id] = CellView(cell_value(cell, unit), paper.get(row.label, {}).get(col.task), cell.status,
                                         cell.marked)
        rows.append(RowView(row, cells, _aggregates(build, row)))
    by_label = {(r.label, r.block): r for r in build.rows}
    deltas = []
    for a, b in spec.pairs:
        for block in dict.fromkeys(r.block for r in build.rows):
            if (a, block) in by_label and (b, block) in by_label:
                ra, rb = by_label[(a, block)], by_label[(b, block)]
                va, vb = (next(v for v in rows if v.row is r) for r in (ra, rb))
                paper_delta = {c.env_id: _difference(va.cells[c.env_id].paper, vb.cells[c.env_id].paper)
                               for c in build.columns}
                deltas.append(DeltaView(a, b, block, {c.env_id: paired_cells(build.cell(ra, c), build.cell(rb, c))
                                                      for c in build.columns}, paper_delta))
    tests = ["success: Wilson 95% interval; PushT score: percentile bootstrap of the mean (2,000 resamples)",
             ("delta: B - A on episodes paired by (training seed, evaluation seed), training seeds pooled; "
             "p: exact McNemar on the discordant pairs (success), paired sign-flip permutation (scores)"),
             ("group means and IQM over tasks: success rates, stratified bootstrap (episodes resampled within "
             "each task, 2,000 resamples, seed 0)"),
             (f"MDE: the smallest |B - A| the delta's test detects at alpha {MDE_ALPHA} with power {MDE_POWER} over "
             "the episodes run, at its observed discordance (exact McNemar; scores: the normal analogue of the "
             "sign-flip test with the observed spread); episodes for the paper's delta: paired episodes per task "
             f"that would detect the paper's own B - A at that discordance ({DEFAULT_DISCORDANCE} where none was "
             "observed)")]
    return TableView(build, unit, rows, deltas, tests)


def unit_scale(unit: str) -> float:
    """Table units per unit of the paired tests (a success fraction, or a score): percent 100,
    fraction 1, counts out of 20 trials 20."""
    return {"fraction": 1.0, "count_of_20": 20.0}.get(unit, 100.0)
