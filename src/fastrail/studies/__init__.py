"""Studies built on the solvers: sweeps, vehicle comparisons, the DP reference and the paper's tables."""
