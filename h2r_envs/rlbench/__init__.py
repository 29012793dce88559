"""RLBench-style tasks re-made in MuJoCo on robosuite (not RLBench; see :mod:`h2r_envs.rlbench.tasks`)."""
