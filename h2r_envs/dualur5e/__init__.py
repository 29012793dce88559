"""Simulated replicas of the paper's dual-arm UR5e tasks (see ``tasks.py``)."""
