"""Settings of the test session."""

from __future__ import annotations

import whirlrom

# The suite calls lower-level functions (transfer(omega), CoupledSystem, trims, simulations)
# thousands of times outside whirlrom's confined entry points; like any such program it limits
# the process to one BLAS thread explicitly (README, "Performance note"), which is what
# importing whirlrom used to do for everyone. tests/test_threads.py checks the confinement
# itself with the pools resized around it.
whirlrom.limit_blas_threads(1)
