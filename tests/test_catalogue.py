"""The task catalogue is generated: the committed page must be what the registry and the figures say."""

from __future__ import annotations

import re
from pathlib import Path

from h2r_eval.catalogue import catalogue_drift, catalogue_markdown, load_figures, record_figures

PAGE = Path(__file__).resolve().parents[1] / "docs" / "tasks" / "README.md"


def test_the_committed_catalogue_is_what_the_registry_says():
    drift = catalogue_drift(PAGE.read_text())
    assert drift == [], "docs/tasks/README.md is stale; regenerate: h2r-eval envs --markdown > docs/tasks/README.md\n" + \
        "\n".join(drift[:6])


def test_a_row_edited_by_hand_is_caught():
    text = PAGE.read_text()
    measured = re.search(r"\| (\d+)/50 \(seeds 0–49\) \|", text)  # the first row measured over 50 seeds
    assert measured is not None
    fake = "49/50" if measured.group(1) == "50" else "50/50"
    edited = text.replace(measured.group(0), f"| {fake} (seeds 0–49) |", 1)
    assert edited != text
    drift = catalogue_drift(edited)
    assert any(line.startswith("-") and fake in line for line in drift)
    assert any(line.startswith("+") and f"{measured.group(1)}/50" in line for line in drift)


def test_every_registered_task_has_measured_figures_and_a_page():
    from h2r_envs.specs import all_specs

    figures = load_figures()
    assert {s.env_id for s in all_specs()} <= set(figures)
    for line in (r for r in catalogue_markdown().splitlines() if r.startswith("| `h2r/")):
        page = line.split("](")[1].split(")")[0]
        assert (PAGE.parent / page).is_file(), page


def test_recording_a_measurement_updates_the_figures(tmp_path):
    path = tmp_path / "figures.json"
    record_figures("h2r/PushT-PushT-v0", {}, {"successes": 9, "episodes": 10, "mean_length": 120.4}, path)
    record_figures("h2r/RLBench-CloseBox-v0", {"action_mode": "delta"},
                   {"successes": 5, "episodes": 5, "mean_length": 160.0}, path)
    figures = load_figures(path)
    assert figures["h2r/PushT-PushT-v0"][""] == {"successes": 9, "episodes": 10, "mean_length": 120}
    assert figures["h2r/RLBench-CloseBox-v0"]["action_mode=delta"]["successes"] == 5
    rows = [r for r in catalogue_markdown(figures).splitlines() if "PushT-PushT" in r]
    assert "9/10 (seeds 0–9)" in rows[0]
