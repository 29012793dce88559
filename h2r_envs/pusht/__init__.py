"""PushT (gym-pusht 0.1.8, pymunk) behind the h2r contract."""
