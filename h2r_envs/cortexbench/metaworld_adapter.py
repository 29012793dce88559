"""Every MetaWorld internal h2r relies on, reached from this one module (MetaWorld 3.1.1, pinned by
``tests/envs/test_metaworld_adapter.py``: an upgrade that moves one fails there, by name).

MetaWorld's envs expect a task object (``MT1`` / ``ML1``) to have been set, which freezes the random
placement vector; CortexBench instead draws placements at every reset. And its ``reset`` returns
positions from before the objects were placed, so the first observation is recomputed here.
"""

from __future__ import annotations

import numpy as np


def draw_placements_at_reset(mw) -> None:
    """What setting a task object does, minus the frozen random vector: every reset draws new object
    and goal positions from the env's ``np_random``."""
    mw._set_task_called = True
    mw._freeze_rand_vec = False
    mw.seeded_rand_vec = True


def observe_the_goal(mw) -> None:
    """Put the goal into the observation (MetaWorld hides it unless told; CortexBench shows it) and
    drop the observation space MetaWorld cached without it."""
    mw._partially_observable = False
    mw.__dict__.pop("sawyer_observation_space", None)


def observation_now(mw) -> np.ndarray:
    """The observation of the scene as it is now: ``[current, previous, goal]`` with the previous
    frame set to the current one (what MetaWorld's reset should return after placing the objects)."""
    current = mw._get_curr_obs_combined_no_goal()
    mw._prev_obs = current
    return np.hstack((current, current, mw._get_pos_goal()))
