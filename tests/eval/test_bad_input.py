"""Bad input and a full disk: one line naming the file and what is wrong, exit 2, nothing else touched."""

from __future__ import annotations

import subprocess

import pytest

from h2r_eval.cli import main

RUN = ["--encoder", "oracle-state", "--suite", "pusht", "--policy", "bc", "--preset", "smoke", "--no-progress"]


def _files(root):
    return {p: p.read_bytes() for p in root.rglob("*") if p.is_file()}


def test_a_malformed_result_file_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    results = tmp_path / "results"
    assert main([*RUN, "--results", str(results)]) == 0
    [record] = (results / "runs").glob("*.json")
    for damage in (record.read_text()[:-40], "[1, 2, 3]"):
        record.write_text(damage)
        before = _files(tmp_path)
        capsys.readouterr()
        assert main([*RUN, "--results", str(results)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and str(record) in err and "move it away" in err
        assert _files(tmp_path) == before


@pytest.fixture
def full_disk(tmp_path):
    """A real 256 KiB tmpfs (root only): writes there fail with ENOSPC."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    yield mount
    subprocess.run(["umount", str(mount)], check=False)


def test_a_full_disk_is_one_line_exit_2_and_replaces_nothing(full_disk, tmp_path, monkeypatch, capsys):
    home = full_disk / "home"
    (home / "demos").mkdir(parents=True)
    keep = home / "demos" / "keep.txt"
    keep.write_text("already here")
    (full_disk / "filler").write_bytes(b"\0" * (200 * 1024))  # leave ~50 KiB: the first demo does not fit
    monkeypatch.setenv("H2R_HOME", str(home))
    assert main([*RUN, "--results", str(tmp_path / "results")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no space left writing" in err and str(home) in err
    assert keep.read_text() == "already here"
    assert not [p for p in home.rglob("*.tmp")], "the partial temp file is removed"
