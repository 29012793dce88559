"""robosuite in h2r: the adapter (:mod:`h2r_envs.robosuite.adapter`, the one module that reaches into
robosuite's internals) and :class:`~h2r_envs.robosuite.env.RobosuiteEnv`, the base of the Robomimic,
RLBench, UR5 and dual-arm envs. Importing this package does not import robosuite."""

from h2r_envs.robosuite.env import RobosuiteEnv

__all__ = ["RobosuiteEnv"]
