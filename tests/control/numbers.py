"""Numbers for the bit-for-bit tests of the control layer's kernels: random ones with a third of
them special (signed zeros, infinities, NaN, extremes), and bitwise equality."""

import numpy as np

SPECIAL = np.array([0.0, -0.0, 1.0, -2.5, 1e-300, -1e300, np.inf, -np.inf, np.nan])


def special(shape, seed):
    """Random numbers, a third of them signed zeros, infinities, NaN and extremes."""
    rng = np.random.default_rng(seed)
    x = rng.normal(size=shape)
    pick = rng.uniform(size=shape) < 0.33
    x[pick] = rng.choice(SPECIAL, size=int(pick.sum()))
    return x


def same(a, b) -> bool:
    """Equal bit for bit: dtype, shape and bytes, so -0.0 differs from 0.0. Any NaN equals any NaN:
    which operand's NaN a product of two NaNs returns is the hardware's choice, and numba may order
    the operands of a product otherwise than numpy (no finite number depends on it)."""
    a, b = np.array(a), np.array(b)
    if a.dtype.kind == "f":
        a[np.isnan(a)], b[np.isnan(b)] = np.nan, np.nan
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
