"""Plain, slow reference implementations that the tests hold the compiled kernels against.

Nothing here is used by the methods themselves. Each module is written from docs/physics.md
independently of the kernel it checks:

- :mod:`~needlebath.reference.contact`: the two-body needle-point motion (signed distance,
  a brute-force first-contact scan, the collision rule, a whole two-body encounter);
- :mod:`~needlebath.reference.dsmc`: the contact DSMC with numpy's generator and the
  simplest exact bound (checked statistically);
- :mod:`~needlebath.reference.encounter`: the encounter operator on the kernels' own random
  stream (checked encounter by encounter);
- :mod:`~needlebath.reference.slide`: the sliding phase of a point on the turning needle,
  integrated from Newton's laws in the lab frame.
"""
