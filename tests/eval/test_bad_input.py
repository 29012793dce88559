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


@pytest.mark.parametrize("which", ["--results", "$H2R_HOME", "--save-policies"])
def test_a_folder_that_names_a_file_is_one_line_exit_2_before_any_work(which, tmp_path, monkeypatch, capsys):
    afile = tmp_path / "a-file"
    afile.write_text("not a folder")
    home, results = tmp_path / "home", tmp_path / "results"
    extra = []
    if which == "$H2R_HOME":
        home = afile
    elif which == "--results":
        results = afile
    else:
        extra = ["--save-policies", str(afile / "sub")]
    monkeypatch.setenv("H2R_HOME", str(home))
    assert main([*RUN, "--results", str(results), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and which in err and f"{afile} is a file" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"], "nothing was recorded or trained"


def test_a_read_only_results_folder_is_refused_before_any_work(tmp_path, monkeypatch, capsys):
    mount = tmp_path / "ro"
    mount.mkdir()
    made = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(mount)], capture_output=True)
    if made.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {made.stderr.decode().strip()}")
    try:
        monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
        assert main([*RUN, "--results", str(mount / "results")]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and "--results" in err and "read-only" in err
        assert not (tmp_path / "home").exists(), "refused before any demo was recorded"
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def test_a_damaged_kept_policy_is_trained_again(tmp_path, monkeypatch, capsys):
    # A partial cell (killed during its evaluation) whose kept policy was then damaged: every rerun
    # failed on it with a raw SafetensorError until the folder was found and removed by hand.
    import json

    from h2r_eval.policies import load_actor

    monkeypatch.setenv("H2R_HOME", str(tmp_path / "home"))
    args = [*RUN, "--results", str(tmp_path / "results"), "--save-policies", str(tmp_path / "keep")]
    assert main(args) == 0
    [record] = (tmp_path / "results" / "runs").glob("*.json")
    data = json.loads(record.read_text())
    [cells] = data["results"].values()
    cell = cells["0"]
    n = len(cell["episodes"])
    cell.update(partial=True, episodes=cell["episodes"][:1])
    data["complete"] = False
    record.write_text(json.dumps(data))
    [weights] = (tmp_path / "keep").rglob("model.safetensors")
    weights.write_bytes(weights.read_bytes()[:10])
    capsys.readouterr()
    assert main(args) == 0
    err = capsys.readouterr().err
    assert f"the kept policy {weights.parent} is damaged" in err and "training it again" in err
    [cell] = json.loads(record.read_text())["results"][next(iter(data["results"]))].values()
    assert "partial" not in cell and len(cell["episodes"]) == n
    load_actor(weights.parent)  # the policy kept now is whole
    assert not list((tmp_path / "keep").rglob("*.tmp")), "no temp folder is left"
