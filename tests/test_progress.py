"""Progress in a log: a plain line now and then for long work, nothing for short work or when asked."""

from __future__ import annotations

import time

import pytest

from h2r_base import progress


@pytest.fixture(autouse=True)
def _quiet_until_now(monkeypatch):
    """Each test starts as a process that has just started: the log quiet since now."""
    monkeypatch.setattr(progress, "_LAST_LINE", [time.monotonic()])


def test_a_long_bar_writes_a_line_now_and_then_to_a_log(monkeypatch, capsys):
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.3)
    t0 = time.monotonic()
    bar = progress.progress_bar(total=8, desc="demos h2r/X", unit="ep")  # capsys: stderr is not a terminal
    for _ in range(8):
        time.sleep(0.1)
        bar.update(1)
    bar.close()
    elapsed = time.monotonic() - t0  # more than 0.8 s on a loaded machine: more intervals, more lines
    lines = capsys.readouterr().err.splitlines()
    assert all(line.startswith("[progress] demos h2r/X: ") for line in lines), lines
    assert 2 <= len(lines) <= int(elapsed / 0.3) + 2, (elapsed, lines)  # one per interval, and the end
    assert lines[-1].startswith("[progress] demos h2r/X: 8/8 ep") and "\r" not in "".join(lines)
    assert len(set(lines)) == len(lines), "the end is not shown twice"


def test_short_work_and_no_progress_write_nothing(monkeypatch, capsys):
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 5.0)
    for _ in progress.progress_bar(range(5), desc="quick"):
        pass
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.05)
    for _ in progress.progress_bar(range(5), desc="off", enabled=False):
        time.sleep(0.05)
    assert capsys.readouterr().err == ""


def test_a_slow_step_still_gets_a_line_every_interval(monkeypatch, capsys):
    """One step longer than the interval: the heartbeat redraws the bar, so the log never goes quiet."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.2)
    bar = progress.progress_bar(total=2, desc="pretrain", unit="step")
    bar.update(1)
    time.sleep(1.0)  # one slow step: five intervals without an update
    bar.update(1)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert sum(line.startswith("[progress] pretrain: 1/2 step") for line in lines) >= 3, lines
    assert lines[-1].startswith("[progress] pretrain: 2/2 step")


def test_a_bar_refreshed_every_step_still_writes_one_line_an_interval(monkeypatch, capsys):
    """set_postfix refreshes the bar at every step (the training loops call it so): in a log that must not
    become a line per step."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.3)
    t0 = time.monotonic()
    bar = progress.progress_bar(total=200, desc="train", unit="step")
    for i in range(200):
        time.sleep(0.005)
        bar.set_postfix(loss=f"{1 / (i + 1):.4f}")
        bar.update(1)
    bar.close()
    elapsed = time.monotonic() - t0
    lines = capsys.readouterr().err.splitlines()
    assert 1 <= len(lines) <= int(elapsed / 0.3) + 2, (elapsed, len(lines))
    assert lines[-1].startswith("[progress] train: 200/200 step") and "loss=0.0050" in lines[-1]


def test_a_run_of_short_bars_is_not_silent_for_an_interval(monkeypatch, capsys):
    """Ten bars of 0.1 s each, one after the other: none lasts an interval, the log still hears from them."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.3)
    for k in range(10):
        bar = progress.progress_bar(total=2, desc=f"features {k}", unit="ep")
        for _ in range(2):
            time.sleep(0.05)
            bar.update(1)
        bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert 2 <= len(lines) <= 8, lines  # ~1 s of work: a line every ~0.3 s, from whichever bar runs


def test_an_iterated_bar_counts_each_step_once_when_the_heartbeat_draws_it(monkeypatch, capsys):
    """``for _ in bar``: tqdm counts in a local and adds what it counted when its clock says a line is due;
    a heartbeat line in between must not move that clock (it did: the training bars of an ACT run
    counted 34 of 20 epochs)."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.2)
    bar = progress.progress_bar(range(12), desc="train", unit="epoch")
    for i in bar:
        time.sleep(0.07 if i % 4 else 0.25)  # now and then a step longer than the interval
        bar.set_postfix(loss="1")
    lines = capsys.readouterr().err.splitlines()
    counts = [int(line.split(": ")[1].split("/")[0]) for line in lines]
    assert all(n <= 12 for n in counts) and "/? epoch" not in "".join(lines), lines
    assert counts == sorted(counts) and lines[-1].startswith("[progress] train: 12/12 epoch"), lines
    assert bar.n == 12


def test_the_run_heartbeat_speaks_between_bars_and_not_over_them(monkeypatch):
    """Phases with no bar at all (checks, loading, starting workers) get a line every interval too; a
    log that a bar spoke in recently gets none."""
    import io

    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.2)
    monkeypatch.setattr(progress, "_RUN_HEARTBEAT", [])
    monkeypatch.setattr(progress, "_LAST_BAR", ["demos h2r/X"])
    log = io.StringIO()  # not a terminal
    stop = progress.start_run_heartbeat(log)
    assert stop is not None and progress.start_run_heartbeat(log) is None, "once per process"
    time.sleep(1.0)  # five intervals with nothing printed
    quiet_lines = log.getvalue().splitlines()
    for _ in range(10):  # a bar printing every 0.1 s: the heartbeat stays out
        progress._LAST_LINE[0] = time.monotonic()
        time.sleep(0.1)
    stop.set()
    lines = log.getvalue().splitlines()
    assert 3 <= len(quiet_lines) <= 6, quiet_lines  # one an interval (a poll early at most)
    assert all(line.startswith("[progress] still running, after demos h2r/X: 0:0") for line in quiet_lines)
    assert len(lines) - len(quiet_lines) <= 1, lines
    progress.stop_run_heartbeat()  # what h2r-eval does when a command returns: the next may start its own
    again = progress.start_run_heartbeat(log)
    assert again is not None
    progress.stop_run_heartbeat()
    assert again.is_set()


def test_inside_an_open_bar_the_run_heartbeat_writes_that_bar(monkeypatch, capsys):
    """A slow training epoch: the quiet log gets the open bar's own line (what runs, how far), not "after
    <the bar>", which would read as if it had finished; once the bar is closed, "after" is true."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.2)
    monkeypatch.setattr(progress, "_RUN_HEARTBEAT", [])
    monkeypatch.setattr(progress, "_OPEN_BARS", [])
    stop = progress.start_run_heartbeat()
    assert stop is not None
    bar = progress.progress_bar(total=3, desc="train dp X", unit="epoch")
    time.sleep(0.7)
    bar.update(1)
    time.sleep(0.5)
    bar.close()
    inside = capsys.readouterr().err.splitlines()
    time.sleep(0.7)
    stop.set()
    after = capsys.readouterr().err.splitlines()
    progress.stop_run_heartbeat()
    assert inside and all(line.startswith("[progress] train dp X: ") for line in inside), inside
    assert any(line.startswith("[progress] train dp X: 1/3 epoch") for line in inside), inside
    assert after and all(line.startswith("[progress] still running, after train dp X: ") for line in after), after


def test_an_iterating_bar_counts_every_slow_step_at_once(monkeypatch, capsys):
    """Epochs longer than the interval after a fast start (tqdm's dynamic miniters would have grown): the
    bar's ``n`` -- what every line shows -- is up to date at each step, not a few steps behind."""
    monkeypatch.setattr(progress, "LOG_INTERVAL_S", 0.2)
    monkeypatch.setattr(progress, "_OPEN_BARS", [])
    lag = []
    bar = progress.progress_bar(range(20), desc="train", unit="epoch")
    for i in bar:
        lag.append(i - bar.n)
        time.sleep(0.04 if i < 10 else 0.3)
    assert lag[12:] == [0] * 8, lag
