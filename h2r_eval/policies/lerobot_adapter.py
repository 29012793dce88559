"""Every lerobot internal h2r relies on, reached from this one module (lerobot 0.4.4, pinned by
``tests/eval/test_lerobot_adapter.py``: an upgrade that moves one fails there, by name).

The lockstep actor reads how many actions a policy still has queued (it renders and encodes a step's
observation only when the policy will read it, and restarts a slot only between chunks), and a
policy whose modules we swapped loads its weights into the swapped model through lerobot's own
safetensors loader.
"""

from __future__ import annotations

from typing import Any


def dp_queued_actions(policy) -> int:
    """Actions a lerobot ``DiffusionPolicy`` still holds from its last chunk."""
    return len(policy._queues["action"])


def dp_queued(policy, key: str) -> list:
    """What a lerobot ``DiffusionPolicy`` holds queued under ``key`` (an observation key, or
    ``"action"``), oldest first (the tests read the observations it will condition on)."""
    return list(policy._queues[key])


def act_queued_actions(policy) -> int:
    """Actions a lerobot ``ACTPolicy`` (without temporal ensembling) still holds from its last chunk."""
    return len(policy._action_queue)


def load_weights(policy_class, model, path: str, device: str) -> Any:
    """``model`` (an instance of ``policy_class`` with our modules swapped in) with the weights of the
    safetensors file ``path``, strictly (every key present, none left over)."""
    return policy_class._load_as_safetensor(model, path, device, True)
