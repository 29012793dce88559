"""The leaderboard: one row per configuration (lighting included), fingerprints that must agree, and the
HTML page in real headless Chromium (opens from file://, no console errors, sorts on click)."""

from __future__ import annotations

import copy
import json
import os
import shutil
from pathlib import Path

import pytest

from h2r_base.errors import ConfigError
from h2r_eval.leaderboard_html import write_leaderboard
from h2r_eval.pipeline import RunRequest, run
from h2r_eval.presets import PRESETS
from h2r_eval.report import leaderboard


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two runs of one encoder: default and disturbed evaluation lighting."""
    root = tmp_path_factory.mktemp("results")
    for lighting in ("default", "disturbed"):
        run(RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                       tasks=["ButtonPress"], lighting=lighting, results_dir=root, progress=False))
    return root


def test_lighting_runs_are_two_rows(results):
    board = leaderboard(results)
    rows = [line for line in board.splitlines() if line.startswith("| oracle-state")]
    assert len(rows) == 2 and sum("eval light disturbed" in r for r in rows) == 1


def test_mixed_fingerprints_are_refused_unless_allowed(results, tmp_path):
    shutil.copytree(results / "runs", tmp_path / "runs")
    path = next(p for p in (tmp_path / "runs").glob("*.json"))
    data = json.loads(path.read_text())
    data["fingerprints"]["packages"]["torch"] = "0.0.1"
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigError, match="version of torch differs"):
        leaderboard(tmp_path)
    board = leaderboard(tmp_path, allow_mismatch=True)
    assert sum("‡" in line for line in board.splitlines() if line.startswith("| oracle-state")) == 2
    assert "fingerprints differ" in board


def test_a_bad_result_file_is_skipped_and_named_and_the_others_load(results, tmp_path, capsys):
    """One damaged file in ``runs/`` no longer breaks every later command on the folder: it is left out,
    named in one line with what recovers it, and the good files make the leaderboard."""
    from h2r_eval.cli import main

    shutil.copytree(results / "runs", tmp_path / "runs")
    good = sorted((tmp_path / "runs").glob("*.json"))
    data = json.loads(good[0].read_text())
    env_id = next(iter(data["results"]))
    cell = next(iter(data["results"][env_id].values()))
    copied = copy.deepcopy(data)
    next(iter(copied["results"][env_id].values()))["episodes"] = cell["episodes"] * 51  # one cell copied 51x
    no_results = {k: v for k, v in data.items() if k != "results"}
    bad = {"two-bytes.json": "{]", "copied.json": json.dumps(copied), "no-results.json": json.dumps(no_results),
           "a-list.json": "[]", "nan-rate.json": json.dumps({**data, "run_id": 7})}
    for name, text in bad.items():
        (tmp_path / "runs" / name).write_text(text)
    capsys.readouterr()
    assert main(["report", "--results", str(tmp_path)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == len(bad) and all(line.startswith("[h2r-eval] skipping result file ") for line in err), err
    for name in bad:
        assert sum(str(tmp_path / "runs" / name) in line for line in err) == 1, name
    assert "repeat a seed" in next(line for line in err if "copied.json" in line)
    board = (tmp_path / "LEADERBOARD.md").read_text()
    assert sum(line.startswith("| oracle-state") for line in board.splitlines()) == len(good) == 2


def _chromium():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,900"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)


def test_html_leaderboard_in_headless_chromium(results, tmp_path):
    if not (shutil.which("chromium") and shutil.which("chromedriver")):
        if os.environ.get("CI"):
            pytest.fail("chromium and chromedriver must be installed in CI (.ci/run installs them)")
        pytest.skip("needs Debian's chromium and chromium-driver (make test installs them where it can)")
    from selenium.webdriver.common.by import By

    _md, page = write_leaderboard(results)
    html = page.read_text()
    assert "http://" not in html and "https://" not in html and "<script src" not in html, "self-contained"
    again = copy.copy(html)
    write_leaderboard(results)
    assert page.read_text() == again, "the same results give the same bytes"
    driver = _chromium()
    try:
        driver.get(Path(page).resolve().as_uri())
        assert driver.title == "h2r leaderboard"
        table = driver.find_element(By.ID, "suite-cortexbench")
        protocol = lambda: [r.find_elements(By.TAG_NAME, "td")[3].text
                            for r in table.find_elements(By.CSS_SELECTOR, "tbody tr")]
        header = table.find_elements(By.TAG_NAME, "th")[3]
        header.click()
        first = protocol()
        assert first == sorted(first)
        header.click()
        assert protocol() == sorted(first, reverse=True) and "sorted-desc" in header.get_attribute("class")
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        assert errors == [], errors
        shot = tmp_path / "leaderboard.png"
        assert driver.save_screenshot(str(shot)) and shot.stat().st_size > 10_000
    finally:
        driver.quit()


def test_a_result_file_of_another_stack_gets_no_new_cells(results, tmp_path):
    shutil.copytree(results / "runs", tmp_path / "runs")
    for path in (tmp_path / "runs").glob("*.json"):
        data = json.loads(path.read_text())
        data["fingerprints"]["packages"]["mujoco"] = "0.0.1"
        data["results"] = {}
        path.write_text(json.dumps(data))
    request = RunRequest(encoder="oracle-state", suite="cortexbench", policy="bc", preset=PRESETS["smoke"],
                         tasks=["ButtonPress"], results_dir=tmp_path, progress=False)
    with pytest.raises(ConfigError, match="was made with other packages \\(mujoco\\)"):
        run(request)


def test_paper_table_chart_labels_stand_ins_and_is_byte_stable():
    from h2r_eval.leaderboard_html import chart_svg

    cell = {"kind": "row", "block": None, "row": "MAE (SSv2)", "stand_in": "random-vit-tiny", "task": "Lift",
            "value": 50.0, "low": 30.0, "high": 70.0, "paper": 94.5}
    table = {"table": "il_res", "cells": [cell, {**cell, "row": "MAE (H2R)", "stand_in": None, "value": 75.0}]}
    svg = chart_svg(table)
    assert "MAE (SSv2) [stand-in: random-vit-tiny]" in svg and "MAE (H2R)" in svg
    assert "MAE (H2R) [stand-in" not in svg
    assert chart_svg(table) == svg


def test_asset_hash_counts_models_not_their_readme(tmp_path, monkeypatch):
    """Editing an asset folder's README keeps the fingerprint; editing a model changes it."""
    from h2r_eval import results as results_module

    pkg = tmp_path / "assetpkg"
    (pkg / "models").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "models" / "box.xml").write_text("<mujoco/>")
    (pkg / "models" / "README.md").write_text("how it was made")
    monkeypatch.syspath_prepend(str(tmp_path))

    def digest():
        results_module._hash_assets.cache_clear()
        return results_module._hash_assets(("assetpkg:models",))

    first = digest()
    (pkg / "models" / "README.md").write_text("how it was made, and why")
    assert digest() == first
    (pkg / "models" / "box.xml").write_text("<mujoco model='box'/>")
    assert digest() != first


def test_own_asset_package_is_recorded_under_its_distribution():
    from h2r_envs.specs import suite_specs
    from h2r_eval.results import package_versions

    versions = package_versions(suite_specs("rlbench"))
    assert "h2r_envs" not in versions and versions["h2r"] != "absent" and versions["robosuite"] != "absent"
