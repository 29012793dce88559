"""CortexBench's MetaWorld tasks (Assembly, ButtonPress, Hammer) on MetaWorld 3.1.1."""
