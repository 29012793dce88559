"""h2r_eval: the harness -- demos, cached frozen features, policies, seeded evaluation, results."""

__version__ = "0.1.0"
