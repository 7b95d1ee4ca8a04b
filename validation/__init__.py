"""The comparison of the rungs: runs the same scenes through the theory, the contact and
encounter DSMC and the MD, attributes each part of a gap to the approximation that makes
it, and writes the report, its charts, its machine-readable results and the regression
checks."""
