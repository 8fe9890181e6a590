"""The hyperbolicity criterion of the fluid-over-mixture two-layer system, pointwise
(docs/numerics.md §8; numerics/reductions.py checks every cell with it)."""
import math

from dilaflow.jit import kernel

GOLDEN = 0.5 * (math.sqrt(5.0) - 1.0)


@kernel(forceinline=True)
def _quartic(lam, u1, c1, u2, c2):
    a = lam - u1
    b = lam - u2
    return (a * a - c1 * c1) * (b * b - c2 * c2)


@kernel(forceinline=True)
def _middle_two(x0, x1, x2, x3):
    """2nd and 3rd smallest of four finite numbers (np.sort's, without an array)."""
    lo1, hi1 = min(x0, x1), max(x0, x1)
    lo2, hi2 = min(x2, x3), max(x2, x3)
    p, q = max(lo1, lo2), min(hi1, hi2)
    return min(p, q), max(p, q)


@kernel
def two_layer_hyperbolic(h1, u1, h2, u2, r, g):
    """Are the four eigenvalues of the two-layer system real? Characteristic polynomial
    ((l-u1)^2 - g h1)((l-u2)^2 - g h2) = r g^2 h1 h2 (layer 1 the upper fluid): the product
    f1 f2 is positive between its 2nd and 3rd roots, and the inner pair is real iff its
    maximum there reaches C = r g^2 h1 h2 (golden-section search, f1 f2 unimodal there)."""
    c1, c2 = math.sqrt(g * h1), math.sqrt(g * h2)
    C = r * g * g * h1 * h2
    a, b = _middle_two(u1 - c1, u1 + c1, u2 - c2, u2 + c2)
    if _quartic(0.5 * (a + b), u1, c1, u2, c2) >= C:
        return True
    x1 = b - GOLDEN * (b - a)
    x2 = a + GOLDEN * (b - a)
    f1, f2 = _quartic(x1, u1, c1, u2, c2), _quartic(x2, u1, c1, u2, c2)
    for _ in range(60):
        if f1 >= C or f2 >= C:
            return True
        if f1 < f2:
            a, x1, f1 = x1, x2, f2
            x2 = a + GOLDEN * (b - a)
            f2 = _quartic(x2, u1, c1, u2, c2)
        else:
            b, x2, f2 = x2, x1, f1
            x1 = b - GOLDEN * (b - a)
            f1 = _quartic(x1, u1, c1, u2, c2)
    return max(f1, f2) >= C * (1.0 - 1e-10)
