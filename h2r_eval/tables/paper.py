"""The paper's numbers, shipped with the package as ``paper_tables.json`` (by the paper's table ids)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

PAPER_TABLES = Path(__file__).with_name("paper_tables.json")


@lru_cache(maxsize=1)
def paper_tables() -> dict[str, Any]:
    """``{"about", "protocol", "tables": {id: {caption, columns, rows | rows_by_<x>, unit?}}}``."""
    return json.loads(PAPER_TABLES.read_text())


def block_names(table: str) -> list[str]:
    """The row blocks of a table (``rows_by_policy``: DP, ACT; ``rows_by_data``: sparse, dense), or none."""
    data = paper_tables()["tables"][table]
    return [b for key, value in data.items() if key.startswith("rows_by_") for b in value]


def block_rows(table: str, block: str | None) -> dict[str, dict[str, Any]]:
    """The paper's rows of one block (``None``: a table without blocks): ``{row: {task: value}}``."""
    data = paper_tables()["tables"][table]
    if block is None:
        return data["rows"]
    return next(value[block] for key, value in data.items() if key.startswith("rows_by_") and block in value)


def paper_rows(table: str) -> list[str]:
    """The row labels (encoder variants) of one paper table, whatever its nesting."""
    data = paper_tables()["tables"][table]
    rows: dict[str, None] = {}
    if "columns" not in data:  # the sub-goal rubric: rows are tasks, encoders the innermost keys
        for per_goal in data["rows"].values():
            for per_encoder in per_goal.values():
                rows.update(dict.fromkeys(per_encoder))
        return list(rows)
    blocks: list[str | None] = [*block_names(table)] or [None]
    for block in blocks:
        rows.update(dict.fromkeys(block_rows(table, block)))
    return list(rows)
