"""``h2r-eval table --list``: every table, its envs, its encoders, what is present and what is missing."""

from __future__ import annotations

from h2r_eval.tables import table_specs
from h2r_eval.tables.build import plan_columns, plan_rows


def list_tables() -> str:
    lines = []
    for table, spec in table_specs().items():
        columns, rows = plan_columns(spec), plan_rows(spec)
        ready = sum(c.registered for c in columns)
        lines.append(f"{table}: {spec.caption}")
        if spec.unsupported:
            lines.append(f"  unsupported: {spec.unsupported}")
        lines.append(f"  envs ({ready}/{len(columns)} registered): " + ", ".join(
            c.env_id + ("" if c.registered else " (needs)") for c in columns))
        seen = set()
        for r in rows:
            if r.label in seen:
                continue
            seen.add(r.label)
            state = "weights present" if r.encoder else r.status
            lines.append(f"  {r.label}: {r.card or '-'} -- {state}")
    return "\n".join(lines) + "\n"
