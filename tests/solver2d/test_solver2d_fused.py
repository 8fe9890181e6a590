"""The fused 2D kernels against the stored end states of the line-gather implementation
(tests/solver2d_ref_cases.py, tests/data/solver2d_ref.npz): Model II + closure C with
mixed/periodic and wall boundaries, Model I order 1, the phi = 0 dam break over a dry bed.
Tolerance 1e-13 relative to the largest |value| of each state row."""
import numpy as np
import pytest

from solver2d_ref_cases import REF, cases, run


@pytest.mark.parametrize("name", list(cases()))
def test_fused_equals_line_gather_reference(name):
    ref = np.load(REF)
    U, t = run(name)
    U0, t0 = ref[name + "_U"], float(ref[name + "_t"])
    assert abs(t - t0) <= 1e-13 * t0
    for r in range(9):
        scale = max(float(np.max(np.abs(U0[r]))), 1e-300)
        assert float(np.max(np.abs(U[r] - U0[r]))) <= 1e-13 * scale, (name, r)
    assert np.max(np.abs(U0[3:])) > 1e-3                  # the reference did move
