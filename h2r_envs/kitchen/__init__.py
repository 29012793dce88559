"""R3M's five Franka Kitchen tasks on gymnasium-robotics' ``FrankaKitchen-v1`` (beyond the paper's suites)."""
