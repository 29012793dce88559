"""A reproduced paper table as text, Markdown, LaTeX (booktabs), CSV or JSON.

Each cell is our value with its 95% interval and the paper's number beside it; delta rows give B - A
and the paired p-value; a footer names the preset, rollouts, training seeds, checkpoint rule, tests,
stand-ins and whatever could not run (with the reason and, for missing weights, the exact path).
"""

from __future__ import annotations

import csv
import io
import json
from typing import Any

from h2r_eval.tables.build import TableBuild
from h2r_eval.tables.summary import RowView, TableView, Value, cell_value, paired_cells, summarise, unit_scale

FORMATS = ("text", "markdown", "latex", "csv", "json")
MARK = "‡"


def _num(v: float | None, unit: str) -> str:
    if v is None:
        return "–"
    return f"{v:.2f}" if unit == "fraction" else f"{v:.1f}"


def _value(v: Value, unit: str, *, interval: bool = True) -> str:
    if v.point is None:
        return "–"
    if unit == "count_of_20":
        return f"{v.k}/{v.n}"
    if not interval:
        return _num(v.point, unit)
    return f"{_num(v.point, unit)} [{v.low:.0f},{v.high:.0f}]" if unit != "fraction" else \
        f"{_num(v.point, unit)} [{v.low:.2f},{v.high:.2f}]"


def _status_word(status: str) -> str:
    """``needs``, ``missing``, ``unsupported`` or ``not run``: the reason goes to the footer."""
    if status.startswith("needs "):
        return "needs"
    return status.split(":")[0]


def row_label(view: RowView) -> str:
    r = view.row
    label = f"{r.block} · {r.label}" if r.block else r.label
    return f"{label} [stand-in: {r.stand_in}]" if r.stand_in else label


def _cell_text(view: RowView, env_id: str, unit: str) -> str:
    c = view.cells[env_id]
    ours = _value(c.ours, unit) if c.ours.point is not None else _status_word(c.status) or "–"
    paper = "" if c.paper is None else f" ({_num(c.paper, unit)})"
    return ours + paper + (MARK if c.marked else "")


def _delta_text(result, unit: str) -> str:
    if result is None:
        return "–"
    scale = 1.0 if unit == "fraction" else 100.0
    return f"{scale * result.difference:+.1f} p={result.p_value:.3g}"


def _aggregate_names(view: TableView) -> list[str]:
    return list(dict.fromkeys(k for r in view.rows for k in r.aggregates))


def grid(view: TableView) -> tuple[list[str], list[list[str]], list[str]]:
    """``(header, body rows, footer lines)`` of the standard layout (rows: encoders; columns: tasks)."""
    build, unit = view.build, view.unit
    aggs = _aggregate_names(view)
    repeated = {c.task for c in build.columns if sum(d.task == c.task for d in build.columns) > 1}
    header = ["row"] + [f"{c.group}/{c.task}" if c.task in repeated else c.task for c in build.columns] + \
             [f"mean {a}" if a != "IQM" else "IQM" for a in aggs]
    body = []
    for r in view.rows:
        body.append([row_label(r)] + [_cell_text(r, c.env_id, unit) for c in build.columns]
                    + [_value(r.aggregates[a], unit) if a in r.aggregates else "–" for a in aggs])
    for d in view.deltas:
        label = f"Δ {d.b} − {d.a}" + (f" ({d.block})" if d.block else "")
        body.append([label] + [_delta_text(d.cells[c.env_id], unit) for c in build.columns] + [""] * len(aggs))
        body.append(["  MDE"] + [_mde_text(d.cells[c.env_id], unit) for c in build.columns] + [""] * len(aggs))
        body.append(["  episodes for the paper's Δ"] + [_needed_text(d.cells[c.env_id], d.paper.get(c.env_id), unit)
                                                       for c in build.columns] + [""] * len(aggs))
    return header, body, footer(view)


def _mde_text(result, unit: str) -> str:
    """``±12.3``: the delta's minimum detectable difference in the table's unit (``>`` the scale: none)."""
    from h2r_eval.stats import detectable

    if result is None:
        return "–"
    mde, scale = detectable(result), unit_scale(unit)
    if mde is None:
        return f"> {scale:g}" if result.test == "exact McNemar" else "–"
    return f"±{scale * mde:.2f}" if unit == "fraction" else f"±{scale * mde:.1f}"


def _needed_text(result, paper_delta: float | None, unit: str) -> str:
    """``275 (paper +4.1)``: paired episodes per task that detect the paper's own B - A."""
    from h2r_eval.stats import episodes_for

    if paper_delta is None:
        return "–"
    shown = f"{paper_delta:+.2f}" if unit == "fraction" else f"{paper_delta:+.1f}"
    if paper_delta == 0:
        return f"– (paper {shown})"
    if result is not None and result.test != "exact McNemar" and not (result.sd or 0.0) > 0:
        return f"– (no spread observed; paper {shown})"  # a score's need scales with a spread not yet seen
    n = episodes_for(paper_delta / unit_scale(unit), result)
    return f"{n if n is not None else '> 10^6'} (paper {shown})"


def rubric_grid(build: TableBuild) -> tuple[list[str], list[list[str]], list[str]]:
    """The sub-goal rubric layout: a line per (task, rubric line), a column per encoder row and per pair."""
    spec, unit = build.spec, "count_of_20"
    rows = [r for r in build.rows]
    by_label = {r.label: r for r in rows}
    pairs = [(a, b) for a, b in spec.pairs if a in by_label and b in by_label]
    header = ["task", "line"] + [f"{r.label} [stand-in: {r.stand_in}]" if r.stand_in else r.label for r in rows] + \
             [f"Δ {b} − {a}" for a, b in pairs]
    body = []
    for col in build.columns:
        task = spec.rubric[col.task]
        for line, subgoal in task.lines.items():
            paper = spec.paper["rows"][col.task][line]
            cells = []
            for r in rows:
                cell = build.cell(r, col)
                v = cell_value(cell, unit, subgoal)
                ours = _value(v, unit) if v.point is not None else _status_word(cell.status) or "–"
                cells.append(f"{ours} ({paper.get(r.label, '–')}/20)" + (MARK if cell.marked else ""))
            deltas = []
            for a, b in pairs:
                res = paired_cells(build.cell(by_label[a], col), build.cell(by_label[b], col), subgoal)
                if res is None:
                    deltas.append("–")
                    continue
                scale = res.n or 1  # counts: the rubric's deltas are in reached episodes
                from h2r_eval.stats import detectable

                mde = detectable(res)
                mde_text = f"±{scale * mde:.1f}" if mde is not None else f"> {scale}"
                deltas.append(f"{res.b_only - res.a_only:+d} p={res.p_value:.3g} MDE {mde_text}")
            body.append([col.task, line] + cells + deltas)
    return header, body, footer(summarise(build))


def footer(view: TableView) -> list[str]:
    build = view.build
    spec = build.spec
    lines = [f"{spec.table}: {spec.caption}",
             "cell: ours [95% interval] (paper)" + ("; count: reached/episodes (paper/20)" if spec.rubric else "")]
    runs = list(build.runs.values())
    if runs:
        n = sorted({len(s) for r in runs for s in r["config"]["eval_seeds"].values()})
        seeds = sorted({",".join(map(str, r["config"]["train_seeds"])) for r in runs})
        lines.append(f"preset {build.preset}; {'/'.join(map(str, n))} evaluation episodes per task and training seed "
                     f"(seeds 100000+i, the same for every row); training seeds {' | '.join(seeds)}")
    rule = "final checkpoint" if build.select == "final" else \
        f"max over training (evaluated every {build.eval_every} epochs and at the end; not the honest number)"
    lines.append(f"checkpoint rule: {rule}")
    lines += view.tests
    if spec.unsupported:
        lines.append(f"unsupported here: {spec.unsupported}; the paper's numbers are shown")
    stand_ins = sorted({f"{r.label} -> {r.stand_in}" for r in build.rows if r.stand_in})
    if stand_ins:
        lines.append("stand-in encoders (not the paper's): " + "; ".join(stand_ins))
    for status in sorted({r.status for r in build.rows if r.status and not spec.unsupported}):
        lines.append(f"{', '.join(sorted({r.label for r in build.rows if r.status == status}))}: {status}")
    needs = [c.env_id for c in build.columns if not c.registered]
    if needs:
        lines.append(f"needs (not registered yet; they run once the envs exist): {', '.join(needs)}")
    if build.conflicts:
        lines.append(f"{MARK} mixed fingerprints (--allow-mismatch): " + "; ".join(build.conflicts))
    if build.numerics:
        lines.append(f"{MARK} {'; '.join(build.numerics)}: a paired p between them pairs the evaluation seeds, but "
                     "their policies are two draws of the training noise (see docs/reproducibility.md)")
    return lines


def _text(header, body, foot) -> str:
    widths = [max(len(r[i]) for r in [header, *body]) for i in range(len(header))]
    fmt = lambda r: "  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip()
    lines = [fmt(header), "  ".join("-" * w for w in widths)] + [fmt(r) for r in body]
    return "\n".join(lines + [""] + foot) + "\n"


def _markdown(header, body, foot) -> str:
    esc = lambda v: v.replace("|", "\\|")
    lines = ["| " + " | ".join(map(esc, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(esc, r)) + " |" for r in body]
    return "\n".join(lines + [""] + [f"* {f}" for f in foot]) + "\n"


def _latex_escape(s: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
                 ("Δ", r"$\Delta$"), ("−", "--"), ("·", r"$\cdot$"), (MARK, r"$^\ddagger$"), ("–", "--")):
        s = s.replace(a, b)
    return s


def _latex(view: TableView, header, body, foot) -> str:
    build = view.build
    groups = [(g, len([c for c in build.columns if c.group == g])) for g in dict.fromkeys(c.group for c in build.columns)]
    n_extra = len(header) - 1 - len(build.columns)
    spec_cols = "l" + "".join("c" * n for _, n in groups) + ("c" * n_extra)
    out = [r"\begin{table}[t]", r"\centering", r"\small", f"\\caption{{{_latex_escape(build.spec.caption)}}}",
           f"\\label{{tab:{build.spec.table}}}", f"\\begin{{tabular}}{{{spec_cols}}}", r"\toprule"]
    if not build.spec.rubric:
        top, rules, col = [""], [], 2
        for g, n in groups:
            top.append(f"\\multicolumn{{{n}}}{{c}}{{{_latex_escape(g)}}}")
            rules.append(f"\\cmidrule(lr){{{col}-{col + n - 1}}}")
            col += n
        top += [""] * n_extra
        out += [" & ".join(top) + r" \\", " ".join(rules)]
        names = ["Encoder"] + [c.task for c in build.columns] + header[1 + len(build.columns):]
    else:
        names = header
    out.append(" & ".join(_latex_escape(h) for h in names) + r" \\")
    out.append(r"\midrule")
    n_rows = len(view.rows) if not build.spec.rubric else len(body)
    for i, r in enumerate(body):
        if i == n_rows and i < len(body):
            out.append(r"\midrule")
        out.append(" & ".join(_latex_escape(v) for v in r) + r" \\")
    out += [r"\bottomrule", r"\end{tabular}", "", "% " + "\n% ".join(foot), r"\end{table}"]
    return "\n".join(out) + "\n"


def records(view: TableView) -> list[dict[str, Any]]:
    """One record per (row or delta, column): what the CSV and JSON outputs hold."""
    build, out = view.build, []
    for r in view.rows:
        for c in build.columns:
            cell = r.cells[c.env_id]
            out.append({"table": build.spec.table, "kind": "row", "block": r.row.block, "row": r.row.label,
                        "encoder": r.row.encoder, "stand_in": r.row.stand_in, "group": c.group, "task": c.task,
                        "env_id": c.env_id, "status": cell.status, "n": cell.ours.n, "value": cell.ours.point,
                        "low": cell.ours.low, "high": cell.ours.high, "paper": cell.paper, "mixed": cell.marked,
                        "p_value": None, "mde": None, "episodes_for_paper_delta": None})
    for d in view.deltas:
        for c in build.columns:
            res = d.cells[c.env_id]
            scale = 1.0 if view.unit == "fraction" else 100.0
            from h2r_eval.stats import detectable, episodes_for

            mde = detectable(res) if res else None
            paper = d.paper.get(c.env_id)
            out.append({"table": build.spec.table, "kind": "delta", "block": d.block, "row": f"{d.b} - {d.a}",
                        "encoder": None, "stand_in": None, "group": c.group, "task": c.task, "env_id": c.env_id,
                        "status": "" if res else "no paired episodes", "n": res.n if res else 0,
                        "value": scale * res.difference if res else None, "low": None, "high": None, "paper": paper,
                        "mixed": False, "p_value": res.p_value if res else None,
                        "mde": scale * mde if mde is not None else None,
                        "episodes_for_paper_delta": (episodes_for(paper / unit_scale(view.unit), res)
                                                     if paper else None)})
    return out


def render(build: TableBuild, fmt: str = "text") -> str:
    """The table in ``fmt`` (one of :data:`FORMATS`)."""
    from h2r_envs.core import check_choice

    check_choice("format", fmt, FORMATS)
    view = summarise(build)
    header, body, foot = rubric_grid(build) if build.spec.rubric else grid(view)
    if fmt == "text":
        return _text(header, body, foot)
    if fmt == "markdown":
        return _markdown(header, body, foot)
    if fmt == "latex":
        return _latex(view, header, body, foot)
    recs = records(view)
    if fmt == "json":
        return json.dumps({"table": build.spec.table, "caption": build.spec.caption, "preset": build.preset,
                           "select": build.select, "unit": view.unit, "cells": recs, "footer": foot}, indent=1) + "\n"
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(recs[0]) if recs else ["table"])
    writer.writeheader()
    writer.writerows(recs)
    return buf.getvalue()
