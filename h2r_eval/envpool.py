"""The evaluation envs of one cell, in this process or spread over worker processes.

:func:`h2r_eval.rollout.evaluate` drives its lockstep envs through an :class:`EnvGroup` addressed by
slot: reset some slots with seeds, read their proprioception, privileged state or frames, step them.

* :class:`LocalEnvs` -- the envs live here (``workers=1``).
* :class:`WorkerEnvs` -- slot ``i`` lives in worker ``i % workers``, a process started with ``spawn``
  (a fresh interpreter: no GL context inherited across a fork), which makes its envs itself and
  renders its own frames. Every call goes to all workers holding the slots first and is collected
  after, so the workers simulate and render side by side while this process encodes and acts.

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

import multiprocessing as mp
import os
import traceback
from collections.abc import Sequence
from typing import Any

from h2r_base.errors import H2RError


class EnvWorkerError(H2RError):
    """An env worker failed (the message carries its traceback's last line) or died."""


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


def _worker(conn, env_id: str, kwargs: dict[str, Any], n: int, render_threads: int) -> None:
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
    naming it (the hung one is killed).
    """

    def __init__(self, env_id: str, kwargs: dict[str, Any], n: int, workers: int, timeout: float = WORKER_TIMEOUT_S):
        self.env_id, self.kwargs, self.n, self.timeout = env_id, dict(kwargs), n, timeout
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
            proc = ctx.Process(target=_worker, args=(child, env_id, kwargs, count, render_threads), daemon=True)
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

    def restart(self) -> None:
        """Stop every worker (killing those that do not stop) and start them again with fresh envs."""
        self.close()
        self._start()

    def close(self) -> None:
        for conn in self.conns:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc in self.procs:
            proc.join(timeout=10)
            if proc.is_alive():
                proc.kill()
                proc.join()


def env_group(env_id: str, kwargs: dict[str, Any], n: int, workers: int = 1, timeout: float = WORKER_TIMEOUT_S):
    """:class:`LocalEnvs` for ``workers <= 1``, else :class:`WorkerEnvs`."""
    return LocalEnvs(env_id, kwargs, n) if workers <= 1 else WorkerEnvs(env_id, kwargs, n, workers, timeout)
