"""numpy's own BLAS and LAPACK, called from numba kernels with the arguments numpy passes them.

numpy's `matmul` hands each 2-d product to OpenBLAS (`cblas_dgemm`, or `cblas_dgemv` when one
operand is a column) and `np.linalg.solve` / `inv` hand each matrix to LAPACK's `dgesv`; OpenBLAS
sums in an order of its own, with FMA, which no loop written here would reproduce. The kernels of
`dawr_mj.control.task_space_kernels` call those very routines of the very library numpy loaded
(numpy's wheel bundles `scipy-openblas64`: ILP64, symbols prefixed `scipy_`, suffixed `64_`),
with the arguments numpy's `matmul.c.src` and `umath_linalg.cpp` compute for C-ordered operands,
so that each product and each solve is numpy's to the bit, without numpy's per-call overhead.

The symbols are bound by name (`llvmlite.binding.load_library_permanently`), so the kernels'
machine code can be cached like any other numba function's.
"""

from __future__ import annotations

import glob
import os

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types


def _numpy_openblas() -> str:
    """The OpenBLAS shared library of numpy's wheel."""
    libs = os.path.join(os.path.dirname(np.__file__), os.pardir, "numpy.libs")
    found = sorted(glob.glob(os.path.join(libs, "libscipy_openblas64_*.so")))
    if not found:
        raise ImportError(f"numpy's OpenBLAS (libscipy_openblas64_*.so) is not in {os.path.abspath(libs)}")
    return found[0]


llvm.load_library_permanently(_numpy_openblas())

_I32, _I64, _F64, _PTR = types.int32, types.int64, types.float64, types.int64  # pointers as addresses
_ROW_MAJOR, _COL_MAJOR, _NO_TRANS, _TRANS = 101, 102, 111, 112  # CBLAS enums

_dgemm = types.ExternalFunction(
    "scipy_cblas_dgemm64_",
    types.void(_I32, _I32, _I32, _I64, _I64, _I64, _F64, _PTR, _I64, _PTR, _I64, _F64, _PTR, _I64),
)
_dgemv = types.ExternalFunction(
    "scipy_cblas_dgemv64_",
    types.void(_I32, _I32, _I64, _I64, _F64, _PTR, _I64, _PTR, _I64, _F64, _PTR, _I64),
)
_dgesv = types.ExternalFunction("scipy_dgesv_64_", types.void(_PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR, _PTR))


@numba.njit(cache=True)
def matmul(a, b, out, b_transposed):
    """out = a @ b as numpy's matmul computes it, for a (m, n) and out (m, p) with contiguous
    rows and b (n, p) with contiguous rows, or (`b_transposed`) b.T for such a b (p, n): the
    transposed view of a C-ordered array (m, n, p > 1). numpy calls `cblas_dgemm(RowMajor, NoTrans,
    NoTrans or Trans, m, p, n, 1, a, lda, b, ldb, 0, out, ldc)` with the row strides as leading
    dimensions."""
    m, n = a.shape
    p = b.shape[0] if b_transposed else b.shape[1]
    _dgemm(_ROW_MAJOR, _NO_TRANS, _TRANS if b_transposed else _NO_TRANS, m, p, n, 1.0, a.ctypes.data,
           a.strides[0] // 8, b.ctypes.data, b.strides[0] // 8, 0.0, out.ctypes.data, out.strides[0] // 8)


@numba.njit(cache=True)
def matvec(a, x, out):
    """out = a @ x[:, None] as numpy's matmul computes a matrix times a column: a (m, n) with
    contiguous rows, x (n,) and out (m,) contiguous (m, n > 1). numpy calls `cblas_dgemv(ColMajor,
    Trans, n, m, 1, a, lda, x, 1, 0, out, 1)`."""
    m, n = a.shape
    _dgemv(_COL_MAJOR, _TRANS, n, m, 1.0, a.ctypes.data, a.strides[0] // 8, x.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)


@numba.njit(cache=True)
def solve_transposed(a, bt, xt):
    """X = np.linalg.solve(a, B) with B = bt.T, written as xt = X.T: a (n, n), bt and xt (k, n).
    numpy copies a and B into column-major buffers and calls `dgesv`; a column-major B is bt's
    rows, and the solution comes back as xt's. Returns dgesv's info: > 0 for a singular a (numpy
    raises LinAlgError then)."""
    n, k = a.shape[0], bt.shape[0]
    lu = a.T.copy()  # column-major a
    for i in range(k):
        for j in range(n):
            xt[i, j] = bt[i, j]
    pivots = np.empty(n, dtype=np.int64)
    ints = np.array([n, k, 0], dtype=np.int64)  # N (= LDA = LDB), NRHS, INFO
    _dgesv(ints.ctypes.data, ints.ctypes.data + 8, lu.ctypes.data, ints.ctypes.data, pivots.ctypes.data,
           xt.ctypes.data, ints.ctypes.data, ints.ctypes.data + 16)
    return ints[2]


@numba.njit(cache=True)
def inverse(a, out):
    """out = np.linalg.inv(a) for a, out (n, n): numpy solves a X = I with `dgesv`. Returns
    dgesv's info: > 0 for a singular a (numpy raises LinAlgError then)."""
    n = a.shape[0]
    xt = np.empty((n, n))
    info = solve_transposed(a, np.eye(n), xt)
    for i in range(n):
        for j in range(n):
            out[i, j] = xt[j, i]
    return info
