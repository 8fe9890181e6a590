"""The one numba decorator of the project: every compiled function is ``@kernel`` (or
``@kernel(option=...)``), a module-level ``numba.njit`` with

- ``cache=True``: compiled once per machine into __pycache__ (it works only for functions
  defined at module level, never for ones built inside a factory);
- ``error_model="numpy"``: a float division by zero gives inf or nan as in numpy (which
  the solvers' finiteness checks then report), where numba's default ("python") tests
  every divisor and raises ZeroDivisionError. The test is a compare and a branch per
  division, and it keeps LLVM from vectorising a loop; no result changes where no divisor
  is zero (docs/numerics2d.md §5: the stored references and eight 2D runs bit for bit,
  and the 2D full-model step ~9 % faster).

Further options (``parallel``, ``inline``, ``_nrt``) pass through unchanged
(kernels/__init__.py for when to use them).
"""
from numba import njit

OPTIONS = dict(cache=True, error_model="numpy")


def kernel(fn=None, **options):
    """``@kernel`` or ``@kernel(**options)``: numba.njit with OPTIONS and these options."""
    if fn is None:
        return njit(**OPTIONS, **options)
    return njit(**OPTIONS, **options)(fn)
