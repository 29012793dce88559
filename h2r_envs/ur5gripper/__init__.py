"""UR5e + Robotiq 2F-85 replicas of the paper's real single-arm gripper tasks."""
