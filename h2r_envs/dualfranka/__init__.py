"""Simulated replicas of the paper's dual-arm Franka tasks (see ``tasks.py``)."""
