"""The evaluation envs of one cell, in this process or spread over worker processes.

:func:`h2r_eval.rollout.evaluate` drives its lockstep envs through an :class:`EnvGroup` addressed by
slot: reset some slots with seeds, read their proprioception, privileged state or frames, step them.

* :class:`LocalEnvs` -- the envs live here (``workers=1``).
* :class:`WorkerEnvs` -- slot ``i`` lives in worker ``i % workers``, a process started with ``spawn``
  (a fresh interpreter: no GL context inherited across a fork), which makes its envs itself and
  renders its own frames. Every call goes to all workers holding the slots first and is collected
  after, so the workers simulate and render side by side while this process encodes and acts.

The same workers record expert demos (:meth:`WorkerEnvs.imap_unordered` with a job function: one
seed per worker at a time, the next as each finishes; :mod:`h2r_eval.data`). Every worker dies with
its parent, whatever ends the parent (:func:`tie_to_parent`): a SIGKILLed, OOM-killed or pre-empted run
leaves no process holding memory and a GL context; Ctrl-C is the parent's alone (the workers ignore
SIGINT), which stops them and prints one line.

Each env computes the same thing wherever it lives, and which seed meets which slot depends on the
episodes alone, so per-episode outcomes do not depend on the number of workers
(``tests/eval/test_envpool.py``).

Why not Gymnasium's ``AsyncVectorEnv``: it steps and resets every sub-env together, while the
evaluation steps only its unfinished envs, resets single slots with given seeds (a finished env
takes the next seed while the others go on) and reads frames only on the steps the actor looks (lazy
pixels); ``call_async`` reaches every sub-env, not a subset. ``bench/scaling.py --peer async``
measures the difference against a plain ``AsyncVectorEnv`` loop.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import multiprocessing.connection
import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Any

from h2r_base.errors import H2RError


class EnvWorkerError(H2RError):
    """An env worker failed (the message carries its traceback's last line) or died."""


#: Seconds between a worker's checks that its parent is alive (the portable fallback of the parent-death
#: signal; also what catches a parent that died before the signal was armed).
PARENT_POLL_S = 1.0
_PR_SET_PDEATHSIG = 1


def tie_to_parent(parent_pid: int) -> None:
    """In a worker process, first thing: die with the parent ``parent_pid``, and leave Ctrl-C to it.

    On Linux the kernel sends SIGKILL when the parent dies (``prctl(PR_SET_PDEATHSIG)``; the parent
    here is the thread that started the worker, and every pool is started from the calling thread of
    the evaluation or recording that owns it). Everywhere, a daemon thread checks every
    :data:`PARENT_POLL_S` seconds that the parent is still the parent (an orphan is re-parented) and
    exits if not. SIGINT is ignored: a terminal's Ctrl-C reaches the whole process group, and the
    parent, which handles it, stops the workers itself (one line, not a traceback per worker).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no libc symbol: the watchdog below still holds
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="h2r-parent-watchdog", daemon=True).start()


def _make(env_id: str, kwargs: dict[str, Any]):
    import gymnasium as gym

    import h2r_envs  # noqa: F401  (registers the ids in a fresh interpreter)

    return gym.make(env_id, **kwargs)


def _call(env, method: str, args: tuple):
    if method == "reset":
        env.reset(seed=args[0])
        return None
    if method == "step":
        _, reward, terminated, truncated, info = env.step(args[0])
        return float(reward), bool(terminated), bool(truncated), info
    return getattr(env.unwrapped, method)()  # agent_pos, privileged_state, render_pixels


class LocalEnvs:
    """The envs in this process."""

    def __init__(self, env_id: str, kwargs: dict[str, Any], n: int):
        self.envs = [_make(env_id, kwargs) for _ in range(n)]

    def call(self, method: str, slots: Sequence[int], args: Sequence[tuple] | None = None) -> list[Any]:
        """``method`` on the env of every slot (``args[k]`` for ``slots[k]``); results in slot order."""
        args = args if args is not None else [()] * len(slots)
        return [_call(self.envs[i], method, a) for i, a in zip(slots, args)]

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _worker(conn, env_id: str, kwargs: dict[str, Any], n: int, render_threads: int, parent_pid: int,
            job: Callable | None) -> None:
    tie_to_parent(parent_pid)
    # Mesa's software rasteriser (llvmpipe) starts one thread per core in every process that renders;
    # the workers share the cores, so each gets its share (read when its first GL context is made)
    os.environ.setdefault("LP_NUM_THREADS", str(render_threads))
    try:
        envs = LocalEnvs(env_id, kwargs, n)  # this worker's share, addressed by local slot
    except Exception as err:  # noqa: BLE001  (reported to the parent, which raises it)
        conn.send(("error", f"making {env_id}: {type(err).__name__}: {err}"))
        return
    conn.send(("ready", None))
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            break
        if msg is None:
            break
        method, local, args = msg
        try:
            if method == "job":  # the pool's job function on each slot's env, e.g. recording a demo
                assert job is not None, "a job message needs the pool's job function"
                conn.send(("ok", [job(envs.envs[i], *a) for i, a in zip(local, args)]))
            else:
                conn.send(("ok", envs.call(method, local, args)))
        except Exception as err:  # noqa: BLE001
            tb = traceback.format_exc().strip().splitlines()[-1]
            conn.send(("error", f"{method} failed in an env worker: {type(err).__name__}: {err} ({tb})"))
    envs.close()


#: Seconds a worker may take to answer one call (making its envs, or one batch of resets, steps or
#: frames) before it counts as hung.
WORKER_TIMEOUT_S = 600.0


class WorkerEnvs:
    """``n`` envs over ``workers`` spawned processes (slot ``i`` in worker ``i % workers``).

    A worker that dies, or does not answer within ``timeout`` seconds, is an :class:`EnvWorkerError`
    naming it (the hung one is killed). ``job``: a module-level function ``job(env, *args)`` that
    :meth:`imap_unordered` runs in the workers.
    """

    def __init__(self, env_id: str, kwargs: dict[str, Any], n: int, workers: int, timeout: float = WORKER_TIMEOUT_S,
                 job: Callable | None = None):
        self.env_id, self.kwargs, self.n, self.timeout, self.job = env_id, dict(kwargs), n, timeout, job
        self.workers = max(1, min(workers, n))
        self._start()

    def _start(self) -> None:
        ctx = mp.get_context("spawn")
        env_id, kwargs, n = self.env_id, self.kwargs, self.n
        render_threads = max(1, len(os.sched_getaffinity(0)) // self.workers)
        self.conns, self.procs = [], []
        for w in range(self.workers):
            parent, child = ctx.Pipe()
            count = len(range(w, n, self.workers))
            proc = ctx.Process(target=_worker, args=(child, env_id, kwargs, count, render_threads, os.getpid(),
                                                     self.job), daemon=True)
            proc.start()
            child.close()
            self.conns.append(parent)
            self.procs.append(proc)
        for w in range(self.workers):
            self._receive(w)

    def _died(self, w: int) -> EnvWorkerError:
        self.procs[w].join(timeout=1)
        return EnvWorkerError(f"env worker {w} died (exit code {self.procs[w].exitcode})")

    def _send(self, w: int, msg) -> None:
        try:
            self.conns[w].send(msg)
        except (BrokenPipeError, ConnectionError, OSError):
            raise self._died(w) from None

    def _receive(self, w: int):
        try:
            if not self.conns[w].poll(self.timeout):
                self.procs[w].kill()
                raise EnvWorkerError(f"env worker {w} did not answer within {self.timeout:g} s (killed)")
            status, value = self.conns[w].recv()
        except (EOFError, ConnectionError, OSError):
            raise self._died(w) from None
        if status == "error":
            raise EnvWorkerError(value)
        return value

    def call(self, method: str, slots: Sequence[int], args: Sequence[tuple] | None = None) -> list[Any]:
        """As :meth:`LocalEnvs.call`; every worker holding a slot works at the same time."""
        args = args if args is not None else [()] * len(slots)
        by_worker: dict[int, list[int]] = {}
        for k, slot in enumerate(slots):
            by_worker.setdefault(slot % self.workers, []).append(k)
        for w, ks in by_worker.items():
            self._send(w, (method, [slots[k] // self.workers for k in ks], [args[k] for k in ks]))
        out: list[Any] = [None] * len(slots)
        for w, ks in by_worker.items():
            for k, value in zip(ks, self._receive(w)):
                out[k] = value
        return out

    def imap_unordered(self, jobs: Iterable[tuple]) -> Iterator[Any]:
        """The pool's ``job(env, *args)`` for every ``args`` of ``jobs``, on the first env of each worker:
        every worker takes the next job as it finishes one, and the results come in the order they land.
        Leaving the loop early (an error, Ctrl-C) starts no further job; :meth:`close` then stops the
        running ones."""
        if self.job is None:
            raise ValueError("imap_unordered needs a pool made with job=")
        pending, busy = iter(jobs), set()

        def feed(w: int) -> None:
            args = next(pending, None)
            if args is not None:
                self._send(w, ("job", [0], [args]))
                busy.add(w)

        for w in range(self.workers):
            feed(w)
        while busy:
            ready = mp.connection.wait([self.conns[w] for w in sorted(busy)], timeout=self.timeout)
            if not ready:
                for w in busy:
                    self.procs[w].kill()
                raise EnvWorkerError(f"env workers {sorted(busy)} did not answer within {self.timeout:g} s (killed)")
            for conn in ready:
                w = self.conns.index(conn)  # type: ignore[arg-type]  # wait() returns what it was given
                busy.discard(w)
                (value,) = self._receive(w)
                feed(w)
                yield value

    def restart(self) -> None:
        """Stop every worker (killing those that do not stop) and start them again with fresh envs."""
        self.close()
        self._start()

    def close(self, grace: float = 10.0) -> None:
        """Ask every worker to stop; kill those still running after ``grace`` seconds (0: at once)."""
        for conn in self.conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc in self.procs:
            proc.join(timeout=grace)
            if proc.is_alive():
                proc.kill()
                proc.join()


def env_group(env_id: str, kwargs: dict[str, Any], n: int, workers: int = 1, timeout: float = WORKER_TIMEOUT_S):
    """:class:`LocalEnvs` for ``workers <= 1``, else :class:`WorkerEnvs`."""
    return LocalEnvs(env_id, kwargs, n) if workers <= 1 else WorkerEnvs(env_id, kwargs, n, workers, timeout)
