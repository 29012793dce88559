"""``h2r-eval doctor``: one line per check, the fix beside what fails, exit code 1 on a failure."""

from __future__ import annotations

import io

from h2r_eval import doctor
from h2r_eval.cli import main


def test_doctor_passes_here_and_measures_a_suite(capsys):
    assert main(["doctor", "--suite", "pusht"]) == 0
    out = capsys.readouterr().out
    assert "ok    gl" in out and "MUJOCO_GL=egl draws offscreen" in out
    assert "pinned packages at their pins" in out and "GiB free under" in out
    assert "speed pusht" in out and "env steps/s" in out and "ms per 112x112 frame" in out
    assert out.strip().endswith("all checks passed")


def test_doctor_names_the_fix_and_fails_on_a_wrong_pin(monkeypatch):
    monkeypatch.setattr(doctor, "_pins", lambda: {"numpy": "0.0.1"})
    stream = io.StringIO()
    assert doctor.run_doctor(speed=False, stream=stream) == 1
    out = stream.getvalue()
    assert "FAIL  versions" in out and "numpy 2.2.6 (pinned 0.0.1)" in out and "fix: reinstall the pinned stack" in out
    assert out.strip().endswith("1 problem(s): versions")


def test_doctor_falls_back_from_a_backend_that_does_not_draw(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "glx")   # no X display here: GLX cannot draw, EGL can
    [check] = doctor.check_gl()
    assert check.status == "warn" and "MUJOCO_GL=egl draws" in check.detail and "glx:" in check.detail
    assert check.fix == "set MUJOCO_GL=egl (MUJOCO_GL=glx does not draw)"


def test_doctor_refuses_an_unknown_suite(capsys):
    assert main(["doctor", "--suite", "rlbenc"]) == 2
    assert "did you mean 'rlbench'" in capsys.readouterr().err
