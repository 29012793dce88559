"""Sequential evaluation (``h2r-eval --encoder A,B --until-decided``): stop a paired comparison as soon as
it is decided, with a test that stays valid however often it is looked at.

The test is Robbins' mixture sequential probability ratio test on the discordant pairs. Under the
null (A and B equally good) each discordant pair is B-only with probability 1/2; against it, a
uniform mixture over that probability gives the likelihood ratio

    E = 2^(a + b) * a! b! / (a + b + 1)!        (a: A-only pairs, b: B-only pairs)

a nonnegative martingale under the null with E_0 = 1, so by Ville's inequality the chance that it
*ever* reaches ``1 / alpha`` is at most ``alpha``: the comparison may be checked after every episode
and stopped at the first crossing (H. Robbins, "Statistical methods related to the law of the
iterated logarithm", Ann. Math. Statist. 41, 1970; as an e-process: A. Ramdas, P. Grünwald, V. Vovk,
G. Shafer, "Game-theoretic statistics and safe anytime-valid inference", Statist. Sci. 38, 2023).
It also stops, without a decision, once even all remaining pairs going one way could not reach the
bound (curtailment: stopping without rejecting never adds false positives). It is more conservative
than the fixed-n exact McNemar test: a comparison that runs to the cap is reported with both.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: The level of the sequential test: a pooled difference is "decided" at E >= 1 / ALPHA, the
#: protocol's p < 0.01 (:data:`h2r_eval.validate.ALPHA`).
ALPHA = 0.01
#: Evaluation episodes per (task, training seed) cell added between two looks.
BLOCK = 5


def log_e_value(a_only: int, b_only: int) -> float:
    """``log E`` of the mixture SPRT after ``a_only`` A-only and ``b_only`` B-only discordant pairs."""
    d = a_only + b_only
    return d * math.log(2.0) + math.lgamma(a_only + 1) + math.lgamma(b_only + 1) - math.lgamma(d + 2)


@dataclass(frozen=True)
class Decision:
    """Where a sequential comparison stands after a look."""

    stop: bool
    decided: bool
    """The difference is decided (E reached ``1 / alpha``)."""
    e_value: float
    reason: str


def decide(a_only: int, b_only: int, remaining: int, alpha: float = ALPHA) -> Decision:
    """Stop when the e-value reaches ``1 / alpha`` (decided), or when ``remaining`` more pairs could not
    bring it there in either direction (curtailed), or when nothing remains."""
    bound = -math.log(alpha)
    log_e = log_e_value(a_only, b_only)
    e = math.exp(min(log_e, 700.0))
    if log_e >= bound:
        return Decision(True, True, e, f"decided: E = {e:.3g} >= 1/alpha = {1 / alpha:g}")
    best = max(log_e_value(a_only + remaining, b_only), log_e_value(a_only, b_only + remaining))
    if best < bound:
        why = "the cap is reached" if remaining == 0 else f"even {remaining} more discordant pairs could not decide it"
        return Decision(True, False, e, f"not decided: {why} (E = {e:.3g})")
    return Decision(False, False, e, f"going on: E = {e:.3g}")


def replay(pairs: list[tuple[bool, bool]], cells: int = 1, block: int = BLOCK, alpha: float = ALPHA
           ) -> tuple[int, Decision]:
    """Where ``--until-decided`` would have stopped on paired outcomes already run.

    Args:
        pairs: ``(A succeeded, B succeeded)`` per evaluation episode, in the order they are run: the
            first episode of every cell, then the second, ... (``cells`` of them interleaved).
        cells: (task, training seed) cells the pairs come from.

    Returns:
        Episodes per cell at the stop, and the decision there.
    """
    n = len(pairs) // cells
    a = b = 0
    for k in range(block, n + block, block):
        k = min(k, n)
        a = sum(x and not y for x, y in pairs[: k * cells])
        b = sum(y and not x for x, y in pairs[: k * cells])
        d = decide(a, b, (n - k) * cells, alpha)
        if d.stop:
            return k, d
    return n, decide(a, b, 0, alpha)


def run_until_decided(a, b, *, alpha: float = ALPHA, block: int = BLOCK, log=print):
    """Run two requests (:class:`h2r_eval.pipeline.RunRequest`, one encoder each) in lockstep looks of
    ``block`` more evaluation episodes per cell, and stop both at the first look whose pooled
    :func:`decide` says stop; their cells are then finished with the episodes they have
    (``stopped_early`` records the decision). Returns the two records."""
    from h2r_eval.pipeline import Run, close_early, run
    from h2r_eval.report import paired_comparison

    for r in (a, b):
        r.until_decided = True
    plans = Run(a).plans
    cells = [(len(p.eval_seeds)) for p in plans for _ in a.seeds()]
    cap = max(cells)
    k = 0
    while True:
        k = min(cap, k + block)
        a.eval_limit = b.eval_limit = k
        rec_a, rec_b = run(a), run(b)
        pooled = paired_comparison(rec_a.data, rec_b.data, partial=True).get("pooled")
        a_only, b_only = (pooled.a_only, pooled.b_only) if pooled is not None else (0, 0)
        d = decide(a_only, b_only, sum(max(0, n - k) for n in cells), alpha)
        log(f"[h2r-eval] --until-decided: {k} of {cap} episodes per cell, discordant {a_only} vs {b_only}: {d.reason}")
        if d.stop or k >= cap:
            break
    a.eval_limit = b.eval_limit = None
    note = {"decided": d.decided, "e_value": d.e_value, "alpha": alpha, "test": "mixture SPRT on discordant pairs",
            "reason": d.reason}
    return close_early(a, {**note, "versus": b.encoder_name}), close_early(b, {**note, "versus": a.encoder_name})
