"""The lerobot internals the chunked policies reach (h2r_eval/policies/lerobot_adapter.py), pinned to
the locked version: an upgrade that renames one fails here, by name, instead of in a rollout."""

from __future__ import annotations

import inspect
from importlib.metadata import version

PINNED = "0.4.4"  # requirements.lock


def test_the_locked_lerobot_is_the_one_the_adapter_was_checked_on():
    assert version("lerobot") == PINNED, "re-check h2r_eval/policies/lerobot_adapter.py, then update PINNED"


def test_the_queues_and_the_loader_are_where_the_adapter_reads_them():
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionPolicy
    from lerobot.policies.pretrained import PreTrainedPolicy
    from lerobot.utils.constants import ACTION

    assert ACTION == "action"
    assert "self._queues = {" in inspect.getsource(DiffusionPolicy.reset)
    assert "ACTION: deque(" in inspect.getsource(DiffusionPolicy.reset)
    assert "self._action_queue = deque(" in inspect.getsource(ACTPolicy.reset)
    params = list(inspect.signature(PreTrainedPolicy._load_as_safetensor).parameters)
    assert params == ["model", "model_file", "map_location", "strict"], params
