"""Test support, not part of the public API: the slow plain-Python twins of the compiled kernels
(:mod:`.twin` of the step loop and searches, :mod:`.twin_dp` of the DP reference), written for clarity
and held equal to the kernels by the test suite."""
