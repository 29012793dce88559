"""Table spec files: what one paper table is, and how this harness reproduces it.

A spec (``specs/<table id>.toml``)::

    table = "il_res"            # the paper's table id (tables.json)
    preset = "paper"            # the protocol its cells run with
    pairs = [["MAE (SSv2)", "MAE (H2R)"]]   # rows compared pairwise (a delta row with a paired test)

    [run]                       # run options every cell shares: lighting, demo_lighting,
    lighting = "disturbed"      # env_options, policy, policy_options

    [blocks.DP]                 # the paper's row blocks (rows_by_policy / rows_by_data), each the
    policy = "dp"               # run options it changes

    [rows."MAE (H2R + LightAug)"]   # run options one row changes
    demo_lighting = "randomized"

    [[groups]]                  # the paper's column groups, in its order
    name = "Robomimic"
    policy = "bc"               # optional where blocks or [run] name the policy
    tasks = { MoveCan = "h2r/Robomimic-MoveCan-v0", Square = "h2r/Robomimic-Square-v0" }

The sub-goal rubric table has ``[rubric."<paper task>"]`` entries instead of groups: ``env`` and
``lines = { "<paper line>" = "<subgoal name>" }`` (``is_success`` for the overall success).
``unsupported = "reason"`` marks a table that cannot run here; its paper numbers are still printed.
Rows are not listed: encoder cards name the ``(table, row)`` pairs they fill.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_base.plugins import read_toml
from h2r_eval.tables.paper import block_names, paper_rows, paper_tables

RUN_OPTIONS = ("policy", "lighting", "demo_lighting", "env_options", "policy_options")
FIELDS = ("table", "preset", "pairs", "run", "blocks", "rows", "groups", "rubric", "unsupported")


@dataclass(frozen=True)
class ColumnGroup:
    """One column group of a paper table: its tasks, mapped to env ids, and the policy trained on them."""

    name: str
    tasks: dict[str, str]
    """The paper's task name -> ``h2r/`` env id (which may not be registered yet)."""
    policy: str = ""
    """The policy, where the group fixes it (blocks or ``[run]`` may instead)."""


@dataclass(frozen=True)
class RubricTask:
    """One task of the sub-goal rubric table: its env and which subgoal each of the paper's lines is."""

    env: str
    lines: dict[str, str]


@dataclass(frozen=True)
class TableSpec:
    """A paper table as this harness reproduces it (see the module docstring for the file format)."""

    table: str
    preset: str
    groups: tuple[ColumnGroup, ...] = ()
    run: dict[str, Any] = field(default_factory=dict)
    blocks: dict[str, dict[str, Any]] = field(default_factory=dict)
    rows: dict[str, dict[str, Any]] = field(default_factory=dict)
    pairs: tuple[tuple[str, str], ...] = ()
    rubric: dict[str, RubricTask] = field(default_factory=dict)
    unsupported: str = ""
    path: str = ""

    @property
    def caption(self) -> str:
        return paper_tables()["tables"][self.table]["caption"]

    @property
    def paper(self) -> dict[str, Any]:
        """The paper's entry for this table."""
        return paper_tables()["tables"][self.table]

    def env_ids(self) -> list[str]:
        """Every column's env id, in the paper's order."""
        if self.rubric:
            return [r.env for r in self.rubric.values()]
        return [env_id for g in self.groups for env_id in g.tasks.values()]

    def options(self, block: str | None, group: ColumnGroup | None, row: str) -> dict[str, Any]:
        """The run options of one cell: ``[run]``, then the group's policy, the block's, the row's."""
        out = dict(self.run)
        if group is not None and group.policy:
            out["policy"] = group.policy
        out.update(self.blocks.get(block, {}) if block else {})
        out.update(self.rows.get(row, {}))
        return out


def _check_options(options: dict[str, Any], where: str) -> dict[str, Any]:
    unknown = sorted(set(options) - set(RUN_OPTIONS))
    if unknown:
        raise ConfigError(f"{where}: unknown run options {unknown} (valid: {', '.join(RUN_OPTIONS)})")
    return dict(options)


def load_table_spec(path: str | Path) -> TableSpec:
    """Parse and check one spec file against the paper's table.

    Raises:
        ConfigError: unknown fields or run options, or groups, tasks, blocks, rows, pairs or rubric
            lines that differ from the paper's.
        UnknownNameError: a table id the paper does not have.
    """
    path = Path(path)
    data = read_toml(path, what="table spec")
    where = f"table spec {path}"
    unknown = sorted(set(data) - set(FIELDS))
    if unknown or "table" not in data:
        raise ConfigError(f"{where}: needs 'table'; unknown fields {unknown}")
    tables = paper_tables()["tables"]
    if data["table"] not in tables:
        raise UnknownNameError(f"paper table (in {path.name})", data["table"], tables)
    table = data["table"]
    paper = tables[table]
    groups = tuple(ColumnGroup(g["name"], dict(g["tasks"]), g.get("policy", "")) for g in data.get("groups", []))
    columns = paper.get("columns", {})
    if [g.name for g in groups] != list(columns):
        raise ConfigError(f"{where}: groups {[g.name for g in groups]} differ from the paper's {list(columns)}")
    for g in groups:
        if list(g.tasks) != columns[g.name]["tasks"]:
            raise ConfigError(f"{where}: group {g.name} tasks {list(g.tasks)} differ from the paper's "
                              f"{columns[g.name]['tasks']}")
    blocks = {k: _check_options(v, f"{where} block {k}") for k, v in data.get("blocks", {}).items()}
    if sorted(blocks) != sorted(block_names(table)):
        raise ConfigError(f"{where}: blocks {sorted(blocks)} differ from the paper's {sorted(block_names(table))}")
    labels = set(paper_rows(table))
    rows = {k: _check_options(v, f"{where} row {k}") for k, v in data.get("rows", {}).items()}
    pairs = tuple(tuple(p) for p in data.get("pairs", []))
    for label in [*rows, *(r for p in pairs for r in p)]:
        if label not in labels:
            raise UnknownNameError(f"row of {table}", label, labels)
    rubric = {k: RubricTask(v["env"], dict(v["lines"])) for k, v in data.get("rubric", {}).items()}
    if "columns" not in paper:
        if list(rubric) != list(paper["rows"]):
            raise ConfigError(f"{where}: rubric tasks {list(rubric)} differ from the paper's {list(paper['rows'])}")
        for task, r in rubric.items():
            if list(r.lines) != list(paper["rows"][task]):
                raise ConfigError(f"{where}: rubric lines of {task} differ from the paper's {list(paper['rows'][task])}")
    return TableSpec(table, data.get("preset", "paper"), groups, _check_options(data.get("run", {}), f"{where} [run]"),
                     blocks, rows, pairs, rubric, data.get("unsupported", ""), str(path))
