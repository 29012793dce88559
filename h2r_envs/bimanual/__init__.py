"""Shared pieces of the dual-arm replicas (robosuite two-arm scene, env, expert); the suites are ``dualfranka`` and ``dualur5e``."""
