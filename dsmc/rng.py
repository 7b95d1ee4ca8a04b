"""The DSMC's random numbers: re-exported from :mod:`needlebath._rng`, the one xoshiro256**
generator (with its seeding and plain-Python twin) that the DSMC and the MD share."""

from needlebath._rng import (STATE_WORDS, PyXoshiro, exponential, next_u64, normal, normal_box_muller,
                             seed_states, uniform, uniform_open)

__all__ = ["seed_states", "PyXoshiro", "STATE_WORDS", "next_u64", "uniform", "uniform_open",
           "exponential", "normal", "normal_box_muller"]
