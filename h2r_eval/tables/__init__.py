"""The table seam: one declarative spec file per paper table, discovered from ``specs/*.toml``.

The paper's numbers ship with the package (``paper_tables.json``: captions, column groups, rows and
values of every table, by the paper's own ids). A spec says how to reproduce one table here::

    table = "il_res"            # the paper's table id
    preset = "paper"            # the protocol its cells run with

    [[groups]]                  # the paper's column groups, in its order
    name = "Robomimic"
    policy = "bc"               # a registered policy
    tasks = { MoveCan = "h2r/Robomimic-MoveCan-v0", Square = "h2r/Robomimic-Square-v0" }

    [run]                       # run options every cell shares (e.g. lighting = "disturbed")

``unsupported = "reason"`` marks a table that cannot run here (its numbers are still printed). The
rows are not listed: encoder cards name the ``(table, row)`` pairs they fill. Adding a table is one
new file in ``specs/``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from h2r_base.errors import ConfigError, UnknownNameError
from h2r_base.plugins import declarations_in, read_toml

PAPER_TABLES = Path(__file__).with_name("paper_tables.json")
SPECS_DIR = Path(__file__).with_name("specs")


@dataclass(frozen=True)
class ColumnGroup:
    """One column group of a paper table: its tasks, mapped to env ids, and the policy trained on them."""

    name: str
    policy: str
    tasks: dict[str, str]
    """The paper's task name -> ``h2r/`` env id (which may not be registered yet)."""


@dataclass(frozen=True)
class TableSpec:
    """A paper table as this harness reproduces it (see the module docstring for the file format)."""

    table: str
    preset: str
    groups: tuple[ColumnGroup, ...]
    run: dict[str, Any] = field(default_factory=dict)
    unsupported: str = ""
    path: str = ""

    @property
    def caption(self) -> str:
        return paper_tables()["tables"][self.table]["caption"]

    def env_ids(self) -> list[str]:
        """Every column's env id, in the paper's order."""
        return [env_id for g in self.groups for env_id in g.tasks.values()]


@lru_cache(maxsize=1)
def paper_tables() -> dict[str, Any]:
    """The paper's numbers: ``{"about", "protocol", "tables": {id: {caption, columns, rows...}}}``."""
    return json.loads(PAPER_TABLES.read_text())


def paper_rows(table: str) -> list[str]:
    """The row labels (encoder variants) of one paper table, whatever its nesting."""
    data = paper_tables()["tables"][table]
    rows: dict[str, None] = {}
    if "columns" not in data:  # the sub-goal rubric: rows are tasks, encoders the innermost keys
        for per_goal in data["rows"].values():
            for per_encoder in per_goal.values():
                rows.update(dict.fromkeys(per_encoder))
        return list(rows)
    for key, value in data.items():
        if key == "rows":
            rows.update(dict.fromkeys(value))
        elif key.startswith("rows_by_"):
            for group in value.values():
                rows.update(dict.fromkeys(group))
    return list(rows)


def load_table_spec(path: str | Path) -> TableSpec:
    """Parse and check one spec file against the paper's table.

    Raises:
        ConfigError: unreadable TOML, unknown fields, a table id the paper does not have, or groups
            and tasks that differ from the paper's columns.
    """
    path = Path(path)
    data = read_toml(path, what="table spec")
    unknown = sorted(set(data) - {"table", "preset", "groups", "run", "unsupported"})
    if unknown or "table" not in data or "groups" not in data:
        raise ConfigError(f"table spec {path}: needs 'table' and 'groups'; unknown fields {unknown}")
    tables = paper_tables()["tables"]
    if data["table"] not in tables:
        raise UnknownNameError(f"paper table (in {path.name})", data["table"], tables)
    columns = tables[data["table"]].get("columns", {})
    groups = tuple(ColumnGroup(g["name"], g["policy"], dict(g["tasks"])) for g in data["groups"])
    if [g.name for g in groups] != list(columns):
        raise ConfigError(f"table spec {path}: groups {[g.name for g in groups]} differ from the paper's {list(columns)}")
    for g in groups:
        if list(g.tasks) != columns[g.name]["tasks"]:
            raise ConfigError(f"table spec {path}: group {g.name} tasks {list(g.tasks)} differ from the paper's "
                              f"{columns[g.name]['tasks']}")
    return TableSpec(data["table"], data.get("preset", "paper"), groups, dict(data.get("run", {})),
                     data.get("unsupported", ""), str(path))


@lru_cache(maxsize=1)
def table_specs() -> dict[str, TableSpec]:
    """Every spec under ``specs/``, by table id (the file name must be the id)."""
    return declarations_in(SPECS_DIR, load_table_spec, lambda spec: spec.table, what="table spec")


def get_table_spec(table: str) -> TableSpec:
    """The spec of ``table``; raises :class:`UnknownNameError` with the closest match."""
    specs = table_specs()
    if table not in specs:
        raise UnknownNameError("table", table, specs)
    return specs[table]
