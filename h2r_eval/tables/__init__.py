"""The table seam: one declarative spec file per paper table, discovered from ``specs/*.toml``.

The paper's numbers ship with the package (:mod:`h2r_eval.tables.paper`); the spec format is in
:mod:`h2r_eval.tables.spec`; :mod:`h2r_eval.tables.build` runs a table's missing cells and collects
them; :mod:`h2r_eval.tables.render` prints them beside the paper's. Adding a table is one new file
in ``specs/``.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from h2r_base.errors import UnknownNameError
from h2r_base.plugins import declarations_in
from h2r_eval.tables.paper import PAPER_TABLES, block_names, block_rows, paper_rows, paper_tables
from h2r_eval.tables.spec import ColumnGroup, RubricTask, TableSpec, load_table_spec

__all__ = ["PAPER_TABLES", "SPECS_DIR", "ColumnGroup", "RubricTask", "TableSpec", "block_names", "block_rows",
           "get_table_spec", "load_table_spec", "paper_rows", "paper_tables", "table_specs"]

SPECS_DIR = Path(__file__).with_name("specs")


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
