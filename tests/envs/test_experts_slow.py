"""End to end (slow): every registered task's expert keeps the success rate the catalogue reports."""

from __future__ import annotations

import pytest

from h2r_eval.expert_stats import measure_expert
from tests.conftest import h2r_ids


@pytest.mark.slow
@pytest.mark.parametrize("env_id", h2r_ids())
def test_expert_success_over_twenty_seeds(env_id):
    stats = measure_expert(env_id, 20, progress=False)
    assert stats["rate"] >= 0.9, stats
