"""Progress bars: a live bar on a terminal; in a log, a short line now and then; nothing when asked.

A log file of a long run should not grow by a carriage-return update per step, nor stay silent for
ten minutes. On an interactive terminal a bar is ``tqdm``'s own. When stderr is not a terminal (a
log file, a pipe, CI) a bar that lasts longer than :data:`LOG_INTERVAL_S` writes one plain line
every :data:`LOG_INTERVAL_S` seconds (``[progress] demos h2r/…: 40/200 ep [01:02<04:08, …]``: what,
how far, the rate) -- also while one slow step holds it, or while a run of bars each shorter than
that would leave the log quiet (a heartbeat thread redraws the bar running then) -- and a last one
when it ends; a short bar in a log that spoke recently writes nothing. ``enabled=False`` (``--no-progress``) writes
nothing anywhere.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Iterable
from typing import Any

from tqdm.auto import tqdm
from tqdm.std import tqdm as plain_tqdm

#: Seconds between two progress lines in a log (and before the first).
LOG_INTERVAL_S = 30.0
#: When this process last wrote a progress line (its start before the first): the log's silence, which
#: any bar running then breaks -- so a run of short bars is not silent for minutes either.
_LAST_LINE = [time.monotonic()]


class _NoBareBreaks:
    """stderr without the lone ``"\\r"`` / ``"\\n"`` tqdm writes around its bar."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> None:
        if text not in ("", "\r", "\n"):
            self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()


class LogProgress(plain_tqdm):
    """A bar for a log: each display is one line ending in a newline (see the module's docstring)."""

    def __init__(self, *args: Any, **kwargs: Any):
        # miniters=1: tqdm's dynamic miniters grow on slow iterations (epochs), and an iterating bar adds
        # its steps to ``n`` only every miniters steps -- a heartbeat line then showed 8/20 epochs at 18
        kwargs.update(file=_NoBareBreaks(sys.stderr), mininterval=LOG_INTERVAL_S, delay=LOG_INTERVAL_S, miniters=1,
                      maxinterval=max(LOG_INTERVAL_S, 10.0), ascii=True, dynamic_ncols=False, leave=True,
                      bar_format="{desc}: {n_fmt}/{total_fmt} {unit} [{elapsed}<{remaining}, {rate_fmt}{postfix}]")
        self._shown_n: float | None = None
        self._beating = self._closing = False
        super().__init__(*args, **kwargs)
        self._stop = threading.Event()
        if not self.disable:
            _OPEN_BARS.append(self)
            threading.Thread(target=self._heartbeat, name="progress-heartbeat", daemon=True).start()

    def _heartbeat(self) -> None:
        """Redraw the bar when the log has been quiet for a whole interval (a slow step, or short bars
        before this one that wrote nothing)."""
        poll = LOG_INTERVAL_S / 10  # a look every 3 s: the log is never quiet for more than an interval
        while not self._stop.wait(poll):
            if time.monotonic() - _LAST_LINE[0] >= LOG_INTERVAL_S - poll:
                self.beat()

    def beat(self) -> None:
        """Write the bar's line now, moved or not (the log has been quiet for an interval)."""
        self._beating = True
        try:
            self.refresh()
        finally:
            self._beating = False

    def display(self, msg: str | None = None, pos: int | None = None) -> bool:
        # a line per interval whatever asks for it (set_postfix refreshes at every step), the heartbeat's,
        # and the end once; never a clear
        if msg == "" or (self.n == self._shown_n and not self._beating):
            return True
        if not (self._closing or self._beating) and time.monotonic() - _LAST_LINE[0] < LOG_INTERVAL_S:
            return True
        # tqdm's own clock (last_print_t) stays tqdm's: iterating, it counts steps in a local and adds them
        # only when that clock says a line is due, so moving it here counted steps twice (34/20 epochs)
        self._shown_n, _LAST_LINE[0] = self.n, time.monotonic()
        self.fp.write(f"[progress] {self.__str__() if msg is None else msg}".rstrip() + "\n")
        self.fp.flush()
        return True

    def close(self) -> None:
        if hasattr(self, "_stop"):
            self._stop.set()
        if self in _OPEN_BARS:
            _OPEN_BARS.remove(self)
        self._closing = True
        super().close()


def progress_bar(iterable: Iterable | None = None, *, enabled: bool = True, **kwargs: Any) -> tqdm:
    """``tqdm(iterable, **kwargs)`` on a terminal, :class:`LogProgress` elsewhere, silent unless ``enabled``.

    ``leave`` defaults to ``False`` on a terminal (finished bars disappear); every other keyword is tqdm's.
    """
    if not enabled:
        return tqdm(iterable, disable=True, **kwargs)
    if sys.stderr.isatty():
        kwargs.setdefault("leave", False)
        return tqdm(iterable, **kwargs)
    kwargs.pop("leave", None)
    _LAST_BAR[0] = str(kwargs.get("desc") or _LAST_BAR[0])
    return LogProgress(iterable, **kwargs)


#: The label of the last bar a log was given: what the run heartbeat says it is past.
_LAST_BAR = ["start"]
_RUN_HEARTBEAT: list[threading.Event] = []
#: The log bars not closed yet, newest last: the run heartbeat lets the newest speak for itself.
_OPEN_BARS: list[LogProgress] = []


def start_run_heartbeat(stream=None) -> threading.Event | None:
    """In a log (stderr not a terminal), one line whenever the log has been quiet for an interval, bars
    or none: while a bar is open, that bar's line (``[progress] train dp …: 3/20 epoch [01:02<…]``, as
    its own heartbeat writes it over a slow step); between bars (checks, loading, starting workers)
    ``[progress] still running, after demos h2r/…: 2:31 elapsed`` -- so a log never stays quiet for
    longer than :data:`LOG_INTERVAL_S`. One
    at a time (:func:`stop_run_heartbeat` ends it); returns the event that stops it, or ``None``
    (nothing started) on a terminal or when one runs already."""
    if (stream or sys.stderr).isatty() or _RUN_HEARTBEAT:
        return None
    start, stop = time.monotonic(), threading.Event()

    def beat() -> None:
        poll = LOG_INTERVAL_S / 10  # as the bars' heartbeat looks
        while not stop.wait(poll):
            now = time.monotonic()
            if now - _LAST_LINE[0] >= LOG_INTERVAL_S - poll:  # as a bar's heartbeat: whichever looks first speaks
                if _OPEN_BARS:  # inside a bar: its own line says what is running and how far it is
                    try:
                        _OPEN_BARS[-1].beat()
                        continue
                    except (IndexError, OSError, ValueError):  # closed meanwhile, or its stream is gone
                        pass
                _LAST_LINE[0] = now
                elapsed = int(now - start)
                out = stream or sys.stderr  # looked up each time: whatever stderr is now
                try:
                    out.write(f"[progress] still running, after {_LAST_BAR[0]}: "
                              f"{elapsed // 60}:{elapsed % 60:02d} elapsed\n")
                    out.flush()
                except (OSError, ValueError):  # the stream is gone (closed, a broken pipe): stop speaking
                    return

    _RUN_HEARTBEAT.append(stop)
    threading.Thread(target=beat, name="run-heartbeat", daemon=True).start()
    return stop


def stop_run_heartbeat() -> None:
    """End the run heartbeat (a command that returns stops speaking; the next may start its own)."""
    while _RUN_HEARTBEAT:
        _RUN_HEARTBEAT.pop().set()
