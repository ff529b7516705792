"""Test support, not part of the public API: the slow plain-Python twins of the compiled kernels
(:mod:`.twin` of the step loop, :mod:`.twin_dp` of the DP reference), written for clarity and held
equal to the kernels by the test suite. The searches have no twin: ``tests/test_search_oracles.py``
checks them against scipy and brute-force oracles."""
