"""``results/leaderboard.html``: one self-contained page (no network, opens from ``file://``).

The same sections as ``LEADERBOARD.md`` -- a row per configuration with per-task success and the
overall IQM -- plus a section per paper table that ``h2r-eval table`` has reproduced
(``results/tables/<id>.json``), with a bar chart of ours (95% intervals) and the paper's numbers as
markers. Charts are inline SVG from matplotlib with fixed metadata and hash salt, so the same results
give the same bytes; a few lines of our own JavaScript sort a table by the clicked column.
"""

from __future__ import annotations

import html
import io
import json
from pathlib import Path
from typing import Any

from h2r_base.storage import atomic_write_text
from h2r_envs.specs import get_spec
from h2r_eval.report import INTRO, MARK, cell_text, leaderboard, metric_means, overall, protocol, sections
from h2r_eval.results import RESULTS_DIR, task_outcomes

STYLE = """
body { font-family: sans-serif; margin: 2em; color: #222; max-width: 1400px; }
table { border-collapse: collapse; margin: 1em 0; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 4px 8px; text-align: left; white-space: nowrap; }
th { background: #eef3f8; cursor: pointer; user-select: none; }
th.sorted-asc::after { content: " \\25B2"; } th.sorted-desc::after { content: " \\25BC"; }
.note { color: #555; font-size: 12px; } .chart svg { max-width: 100%; height: auto; }
"""

# Sort a table by the clicked header: numbers by value (a cell's leading number), text otherwise.
SCRIPT = """
function sortKey(cell) {
  const m = cell.textContent.trim().match(/^[+-]?\\d+(\\.\\d+)?/);
  return m ? parseFloat(m[0]) : cell.textContent.trim().toLowerCase();
}
document.querySelectorAll("table.sortable th").forEach((th, col) => {
  th.addEventListener("click", () => {
    const body = th.closest("table").tBodies[0];
    const desc = th.classList.contains("sorted-asc");
    th.parentNode.querySelectorAll("th").forEach(h => h.classList.remove("sorted-asc", "sorted-desc"));
    th.classList.add(desc ? "sorted-desc" : "sorted-asc");
    const rows = Array.from(body.rows);
    rows.sort((a, b) => {
      const x = sortKey(a.cells[col]), y = sortKey(b.cells[col]);
      const c = (typeof x === typeof y) ? (x < y ? -1 : x > y ? 1 : 0) : (typeof x === "number" ? -1 : 1);
      return desc ? -c : c;
    });
    rows.forEach(r => body.appendChild(r));
  });
});
"""


def _table(header: list[str], rows: list[list[str]], table_id: str) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="sortable" id="{table_id}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def suite_section(suite: str, runs: list[dict[str, Any]], marked: set[str]) -> str:
    tasks = list(dict.fromkeys(t for r in runs for t in r["config"]["tasks"]))
    header = ["encoder", "policy", "preset", "protocol"] + [get_spec(t).task for t in tasks] + ["IQM"]
    rows = []
    for r in runs:
        cfg = r["config"]
        cells = []
        for t in tasks:
            text = cell_text(*task_outcomes(r, t))
            for label, value in metric_means(r, t).items():
                text += f"; {label} {value:.3f}"
            cells.append(text)
        agg = overall(r)
        rows.append([cfg["encoder"] + (MARK if r["run_id"] in marked else ""), cfg["policy"], cfg["preset"],
                     protocol(r), *cells, "–" if agg is None else f"{agg[0]:.1f} [{agg[1]:.1f}, {agg[2]:.1f}]"])
    note = f'<p class="note">{MARK} fingerprints differ from another row\'s.</p>' if marked else ""
    return f"<h2>{html.escape(suite)}</h2>" + _table(header, rows, f"suite-{suite}") + note


def chart_svg(table: dict[str, Any]) -> str:
    """Grouped bars per task (ours, with 95% intervals) and the paper's numbers as markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = [c for c in table["cells"] if c["kind"] == "row"]
    tasks = list(dict.fromkeys(c["task"] for c in cells))
    rows = list(dict.fromkeys((c["block"], c["row"]) for c in cells))
    with plt.rc_context({"svg.hashsalt": "h2r", "svg.fonttype": "none", "font.size": 8}):
        fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(tasks) * max(1, len(rows)) ** 0.5), 2.6))
        width = 0.8 / max(1, len(rows))
        for i, key in enumerate(rows):
            mine = {c["task"]: c for c in cells if (c["block"], c["row"]) == key}
            xs = [t + (i - (len(rows) - 1) / 2) * width for t in range(len(tasks))]
            vals = [mine[t]["value"] if mine.get(t) and mine[t]["value"] is not None else 0.0 for t in tasks]
            err = [[max(0.0, v - (mine[t]["low"] or v)) if mine.get(t) and mine[t]["value"] is not None else 0.0
                    for t, v in zip(tasks, vals)],
                   [max(0.0, (mine[t]["high"] or v) - v) if mine.get(t) and mine[t]["value"] is not None else 0.0
                    for t, v in zip(tasks, vals)]]
            label = f"{key[0]} · {key[1]}" if key[0] else key[1]
            stand_in = next((c["stand_in"] for c in mine.values() if c.get("stand_in")), None)
            if stand_in:
                label += f" [stand-in: {stand_in}]"
            ax.bar(xs, vals, width, yerr=err, capsize=2, label=label)
            paper = [mine[t]["paper"] if mine.get(t) else None for t in tasks]
            ax.scatter([x for x, p in zip(xs, paper) if p is not None], [p for p in paper if p is not None],
                       marker="_", s=120, color="black", zorder=3)
        ax.set_xticks(range(len(tasks)), tasks, rotation=20, ha="right")
        ax.set_ylabel(table.get("unit", "percent"))
        ax.legend(fontsize=6, ncol=2, frameon=False)
        ax.set_title(f"{table['table']}: ours (bars, 95% intervals) and the paper (black marks)", fontsize=8)
        fig.tight_layout()
        buf = io.StringIO()
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None})
        plt.close(fig)
    svg = buf.getvalue()
    return svg[svg.index("<svg"):]


def table_section(table: dict[str, Any]) -> str:
    cells = [c for c in table["cells"] if c["kind"] == "row"]
    header = ["block", "row", "task", "ours", "95% interval", "paper", "status"]
    rows = [[c["block"] or "", c["row"] + (f" [stand-in: {c['stand_in']}]" if c["stand_in"] else ""), c["task"],
             "–" if c["value"] is None else f"{c['value']:.1f}",
             "" if c["low"] is None else f"[{c['low']:.1f}, {c['high']:.1f}]",
             "" if c["paper"] is None else f"{c['paper']}", c["status"]] for c in cells]
    foot = "".join(f"<li>{html.escape(f)}</li>" for f in table["footer"])
    return (f"<h2>Paper table {html.escape(table['table'])}</h2><p>{html.escape(table['caption'])}</p>"
            f'<div class="chart">{chart_svg(table)}</div>' + _table(header, rows, f"table-{table['table']}")
            + f'<ul class="note">{foot}</ul>')


def leaderboard_html(results_dir: Path = RESULTS_DIR, *, allow_mismatch: bool = False,
                     found: dict | None = None) -> str:
    parts = [f"<h1>h2r leaderboard</h1><p>{html.escape(' '.join(INTRO))}</p>"]
    found = sections(results_dir, allow_mismatch=allow_mismatch) if found is None else found
    parts += [suite_section(s, runs, marked) for s, (runs, marked) in found.items()]
    if not found:
        parts.append("<p>No runs yet.</p>")
    for path in sorted((Path(results_dir) / "tables").glob("*.json")):
        parts.append(table_section(json.loads(path.read_text())))
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>h2r leaderboard</title>"
            f"<style>{STYLE}</style></head><body>\n" + "\n".join(parts) + f"\n<script>{SCRIPT}</script></body></html>\n")


def write_leaderboard(results_dir: Path = RESULTS_DIR, *, allow_mismatch: bool = False) -> list[Path]:
    """Write ``LEADERBOARD.md`` and ``leaderboard.html``; returns their paths."""
    found = sections(results_dir, allow_mismatch=allow_mismatch)  # the result files, read and checked once
    md = Path(results_dir) / "LEADERBOARD.md"
    atomic_write_text(md, leaderboard(results_dir, found=found))
    html = Path(results_dir) / "leaderboard.html"
    atomic_write_text(html, leaderboard_html(results_dir, found=found))
    return [md, html]
