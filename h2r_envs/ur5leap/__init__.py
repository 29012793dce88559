"""UR5e + LEAP hand replicas of the paper's real dexterous-hand tasks."""
