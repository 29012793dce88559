"""Power of the paired tests: exact McNemar power against closed-form cases and a Monte-Carlo
simulation of the test itself, the minimum detectable difference and episodes needed, the score
analogue, and ``h2r-eval power``."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from h2r_eval.stats import (
    detectable,
    mcnemar_episodes,
    mcnemar_exact,
    mcnemar_mde,
    mcnemar_power,
    mcnemar_rejects,
    score_episodes,
    score_mde,
    score_power,
    sign_flip_test,
)
from tests.conftest import cli_in_process


def test_the_rejection_region_is_scipys_binomtest():
    for d in range(1, 61):
        r = int(mcnemar_rejects(np.array([d]))[0])
        rejected = [k for k in range(d + 1) if sps.binomtest(k, d, 0.5).pvalue <= 0.05]
        assert rejected == [k for k in range(d + 1) if k <= r or k >= d - r], d


def test_closed_form_cases():
    # every pair B-only: the test rejects once 2 / 2^n <= 0.05, i.e. from 6 pairs on
    assert mcnemar_power(5, 1.0, 1.0) == 0.0
    assert mcnemar_power(6, 1.0, 1.0) == pytest.approx(1.0)
    # no difference: the power is the test's size, at most alpha (the exact test is conservative)
    for n, d in ((20, 0.3), (50, 0.5), (200, 0.1)):
        assert 0.0 < mcnemar_power(n, d, 0.0) <= 0.05
    # all pairs discordant: the discordant count is n, the B-only count Binomial(n, (1 + delta) / 2)
    n, delta = 30, 0.4
    r = int(mcnemar_rejects(np.array([n]))[0])
    q = 0.7
    expected = sps.binom.cdf(r, n, q) + sps.binom.sf(n - r - 1, n, q)
    assert mcnemar_power(n, 1.0, delta) == pytest.approx(expected, rel=1e-12)
    assert mcnemar_power(0, 0.3, 0.1) == 0.0
    with pytest.raises(ValueError, match="discordance"):
        mcnemar_power(10, 0.1, 0.3)


@pytest.mark.parametrize(("n", "d", "delta"), [(50, 0.3, 0.2), (25, 0.4, 0.3), (150, 0.1, 0.05), (75, 0.37, 0.13)])
def test_power_matches_a_simulation_of_the_exact_test(n, d, delta):
    rng = np.random.default_rng(n)
    sims, rejected = 3000, 0
    for _ in range(sims):
        u = rng.random(n)
        b = u < (d + delta) / 2  # B-only pairs
        a = (u >= (d + delta) / 2) & (u < d)  # A-only pairs
        rejected += mcnemar_exact(a, b).p_value <= 0.05  # success vectors: A's and B's successes
    # 3000 simulations: standard error <= 0.009
    assert mcnemar_power(n, d, delta) == pytest.approx(rejected / sims, abs=0.03)


def test_minimum_detectable_difference_and_episodes_needed():
    mde = mcnemar_mde(50, 0.3)
    assert mcnemar_power(50, 0.3, mde) >= 0.8 > mcnemar_power(50, 0.3, mde - 0.01)
    assert 0.15 < mde < 0.3
    assert mcnemar_mde(50, 0.3) > mcnemar_mde(200, 0.3) > mcnemar_mde(800, 0.3), "more episodes see smaller gaps"
    assert mcnemar_mde(150, 0.07) < mcnemar_mde(150, 0.37), "fewer discordant pairs: a smaller gap is seen"
    assert mcnemar_mde(3, 0.3) is None, "3 pairs can never reach p <= 0.05"
    n = mcnemar_episodes(0.1, 0.3)
    assert mcnemar_power(n, 0.3, 0.1) >= 0.8 and mcnemar_power(n // 2, 0.3, 0.1) < 0.8
    assert mcnemar_episodes(0.05, 0.3) > 3 * n, "half the gap needs about four times the episodes"
    # a difference larger than the discordance given raises the discordance to it
    assert mcnemar_episodes(0.5, 0.1) == mcnemar_episodes(0.5, 0.5)


def test_score_analogue_matches_the_normal_closed_form_and_a_simulation():
    z = sps.norm.ppf(0.975) + sps.norm.ppf(0.8)
    assert score_mde(100, 0.2) == pytest.approx(z * 0.2 / 10)
    assert score_episodes(0.05, 0.2) == int(np.ceil((z * 0.2 / 0.05) ** 2))
    assert score_power(100, 0.2, score_mde(100, 0.2)) == pytest.approx(0.8, abs=1e-3)
    rng = np.random.default_rng(1)
    n, sd, delta, sims = 40, 0.2, 0.08, 300
    rejected = sum(sign_flip_test(np.zeros(n), rng.normal(delta, sd, n), n_resamples=500, seed=i).p_value <= 0.05
                   for i in range(sims))
    assert score_power(n, sd, delta) == pytest.approx(rejected / sims, abs=0.08)


def test_detectable_reads_the_comparison_made():
    a = np.array([True] * 10 + [False] * 40)
    b = np.array([False] * 5 + [True] * 5 + [True] * 10 + [False] * 30)
    res = mcnemar_exact(a, b)  # 5 A-only, 10 B-only of 50: discordance 0.3
    assert res.discordance == pytest.approx(0.3)
    assert detectable(res) == pytest.approx(mcnemar_mde(50, 0.3))
    flip = sign_flip_test(np.zeros(30), np.linspace(-0.2, 0.4, 30))
    assert flip.sd == pytest.approx(np.linspace(-0.2, 0.4, 30).std(ddof=1))
    assert detectable(flip) == pytest.approx(score_mde(30, flip.sd))


def test_power_command(capsys, h2r_home):
    before = sorted(p.name for p in h2r_home.iterdir())
    rc, out = cli_in_process(["power", "--delta", "0.05", "--episodes", "50", "--discordance", "0.3"], capsys)
    assert rc == 0 and out.out.startswith(f"power {mcnemar_power(50, 0.3, 0.05):.3f} ")
    rc, out = cli_in_process(["power", "--episodes", "50", "--discordance", "0.3"], capsys)
    assert rc == 0 and f"minimum detectable difference: {100 * mcnemar_mde(50, 0.3):.1f} points" in out.out
    rc, out = cli_in_process(["power", "--delta", "0.1"], capsys)
    assert rc == 0 and f"paired episodes per task needed: {mcnemar_episodes(0.1, 0.3)} " in out.out
    assert "the default" in out.out
    for bad in (["--episodes", "0"], ["--delta", "5"], ["--delta", "0.3", "--discordance", "0.1"],
                ["--episodes", "10", "--discordance", "1.5"], ["--episodes", "10", "--alpha", "1"], [],
                ["--episodes", "ten"]):
        rc, out = cli_in_process(["power", *bad], capsys)
        assert rc == 2 and out.out == "" and len(out.err.strip().splitlines()) == 1, (bad, out)
    assert sorted(p.name for p in h2r_home.iterdir()) == before, "nothing written"


def test_the_run_summary_prints_the_mde_under_every_comparison():
    from h2r_eval.report import comparison_table, paired_comparison
    from tests.eval.test_validate import ASSEMBLY, HAMMER, _run

    runs = []
    for name, (a, h) in (("b", (20, 30)), ("a", (10, 25))):
        r = _run(name, {ASSEMBLY: [1] * a + [0] * (50 - a), HAMMER: [1] * h + [0] * (50 - h)})
        r["config"].update(policy="bc", preset="quick")
        runs.append(r)
    text = comparison_table(runs)
    lines = text.splitlines()
    delta = next(i for i, line in enumerate(lines) if line.startswith("| b − a |"))
    result = paired_comparison(runs[1], runs[0])
    expected = [f"±{100 * detectable(result[t]):.1f}" for t in (ASSEMBLY, HAMMER, "pooled")]
    assert lines[delta + 1] == f"| MDE (α 0.05, power 0.8) | {' | '.join(expected)} |"
    assert "MDE: the smallest |B − A| detectable" in text


def test_a_tables_episodes_for_the_papers_delta():
    from h2r_eval.stats import score_episodes
    from h2r_eval.tables.render import _needed_text

    a = np.array([True] * 10 + [False] * 40)
    b = np.array([False] * 5 + [True] * 5 + [True] * 10 + [False] * 30)
    assert _needed_text(mcnemar_exact(a, b), 4.0, "percent") == f"{mcnemar_episodes(0.04, 0.3)} (paper +4.0)"
    assert _needed_text(None, 4.0, "percent") == f"{mcnemar_episodes(0.04, 0.3)} (paper +4.0)"  # the default
    spread = sign_flip_test(np.zeros(30), np.linspace(-0.2, 0.4, 30))
    assert _needed_text(spread, 5.0, "percent") == f"{score_episodes(0.05, spread.sd)} (paper +5.0)"
    # identical scores (two stand-ins of one encoder): no spread to scale by, so no number, not "> 10^6"
    assert _needed_text(sign_flip_test(np.ones(8), np.ones(8)), 5.3, "percent") == "– (no spread observed; paper +5.3)"
    assert _needed_text(spread, 0.0, "percent") == "– (paper +0.0)"
