"""Robomimic tasks on robosuite."""
