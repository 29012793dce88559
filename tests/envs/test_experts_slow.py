"""End to end (slow): every registered task's expert keeps the success rate the catalogue reports."""

from __future__ import annotations

import pytest

from h2r_eval.expert_stats import measure_expert
from tests.conftest import h2r_ids

#: Every id with its defaults, plus the dense (delta) mode of the suites that also have keyframes.
CASES = [(i, {}) for i in h2r_ids()] + [(i, {"action_mode": "delta"}) for i in h2r_ids() if "/RLBench-" in i]


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "options"), CASES, ids=[i + "".join(f"-{v}" for v in o.values()) for i, o in CASES])
def test_expert_success_over_twenty_seeds(env_id, options):
    stats = measure_expert(env_id, 20, progress=False, env_options=options)
    assert stats["rate"] >= 0.9, stats
