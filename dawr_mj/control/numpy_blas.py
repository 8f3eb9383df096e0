"""numpy's own BLAS and LAPACK, called from numba kernels with the arguments numpy passes them.

numpy's `matmul` hands each 2-d product to OpenBLAS (`cblas_dgemm`, or `cblas_dgemv` when one
operand is a column) and `np.linalg.solve` / `inv` hand each matrix to LAPACK's `dgesv`; OpenBLAS
sums in an order of its own, with FMA, which no loop written here would reproduce. The kernels of
`dawr_mj.control.task_space_kernels` call `matmul`, `matvec` and `solve_transposed` of this module,
which give numpy's numbers to the bit in one of two ways, chosen once at import (`BACKEND`):

- "numpy's OpenBLAS": the very routines of the very library numpy loaded, with the arguments
  numpy's `matmul.c.src` and `umath_linalg.cpp` compute for C-ordered operands, without numpy's
  per-call overhead. numpy's wheels bundle `scipy-openblas64` (ILP64, symbols prefixed `scipy_`,
  suffixed `64_`): `numpy.libs/libscipy_openblas64_-*.so` on Linux (auditwheel),
  `numpy/.dylibs/libscipy_openblas64_.dylib` on macOS (delocate),
  `numpy.libs/libscipy_openblas64_-*.dll` on Windows (delvewheel). The symbols are bound by name
  (`llvmlite.binding.load_library_permanently`), so the kernels' machine code can be cached.
- "numpy calls": where no such library exports the three routines (numpy built against MKL, a
  distro's or conda's BLAS), or when the environment sets `DAWR_MJ_NUMPY_BLAS=numpy` (the way to
  force it, as tests/control/test_numpy_blas.py does): each call leaves numba for numpy itself
  (`numba.objmode`) and does the numpy operation the BLAS call reproduces. Slower, the same bits.

numba keys a cached function by its own bytecode, not by its callees', whose machine code it links
in: a kernel calling `matmul` would bring the other backend's code back from the cache. So every
function that calls one of this module's functions, directly or through another such function, is
cached in a folder of the backend's (`__pycache__/<CACHE_FOLDER>`, `_BackendCacheLocator`).
"""

from __future__ import annotations

import ctypes
import glob
import os

import llvmlite.binding as llvm
import numba
import numpy as np
from numba import types
from numba.core import caching

_SYMBOLS = ("scipy_cblas_dgemm64_", "scipy_cblas_dgemv64_", "scipy_dgesv_64_")
_WHEEL_LIBRARIES = (  # numpy's wheels: Linux, macOS, Windows
    os.path.join(os.pardir, "numpy.libs", "libscipy_openblas64_*.so"),
    os.path.join(".dylibs", "libscipy_openblas64_*.dylib"),
    os.path.join(os.pardir, "numpy.libs", "libscipy_openblas64_*.dll"),
)
FORCE_NUMPY_CALLS = "DAWR_MJ_NUMPY_BLAS"
"""The environment variable that, set to "numpy", makes this module call numpy ("numpy calls")
even where numpy's OpenBLAS is found."""


def numpy_openblas() -> str | None:
    """The path of the OpenBLAS library bundled in numpy's wheel, if it exports the routines
    called here; else None."""
    for pattern in _WHEEL_LIBRARIES:
        for path in sorted(glob.glob(os.path.join(os.path.dirname(np.__file__), pattern))):
            try:
                library = ctypes.CDLL(path)
            except OSError:
                continue
            if all(hasattr(library, symbol) for symbol in _SYMBOLS):
                return os.path.abspath(path)
    return None


def _choose_backend() -> tuple[str, str | None]:
    """(BACKEND, the library's path or None)."""
    forced = os.environ.get(FORCE_NUMPY_CALLS, "")
    if forced not in ("", "numpy"):
        raise ImportError(f"{FORCE_NUMPY_CALLS}={forced!r}: only 'numpy' (force numpy calls) is known")
    library = None if forced else numpy_openblas()
    return ("numpy's OpenBLAS" if library else "numpy calls"), library


BACKEND, LIBRARY = _choose_backend()
"""BACKEND: "numpy's OpenBLAS" or "numpy calls" (see the module's docstring); LIBRARY: the
OpenBLAS library's path, or None."""
CACHE_FOLDER = "openblas" if LIBRARY else "numpy_calls"
"""The folder, inside numba's cache folder, of the functions whose machine code depends on BACKEND."""


# ---- numpy's OpenBLAS ---------------------------------------------------------------------------

if LIBRARY:
    llvm.load_library_permanently(LIBRARY)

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
def _openblas_matmul(a, b, out, b_transposed):
    """`matmul` by `cblas_dgemm(RowMajor, NoTrans, NoTrans or Trans, m, p, n, 1, a, lda, b, ldb, 0,
    out, ldc)` with the row strides as leading dimensions, as numpy calls it."""
    m, n = a.shape
    p = b.shape[0] if b_transposed else b.shape[1]
    _dgemm(_ROW_MAJOR, _NO_TRANS, _TRANS if b_transposed else _NO_TRANS, m, p, n, 1.0, a.ctypes.data,
           a.strides[0] // 8, b.ctypes.data, b.strides[0] // 8, 0.0, out.ctypes.data, out.strides[0] // 8)


@numba.njit(cache=True)
def _openblas_matvec(a, x, out):
    """`matvec` by `cblas_dgemv(ColMajor, Trans, n, m, 1, a, lda, x, 1, 0, out, 1)`, as numpy calls it."""
    m, n = a.shape
    _dgemv(_COL_MAJOR, _TRANS, n, m, 1.0, a.ctypes.data, a.strides[0] // 8, x.ctypes.data, 1, 0.0,
           out.ctypes.data, 1)


@numba.njit(cache=True)
def _openblas_solve_transposed(a, bt, xt):
    """`solve_transposed` by `dgesv`: numpy copies a and B into column-major buffers and calls it;
    a column-major B is bt's rows, and the solution comes back as xt's."""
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


# ---- numpy calls --------------------------------------------------------------------------------


@numba.njit(cache=True)
def _numpy_matmul(a, b, out, b_transposed):
    """`matmul` by numpy's `a @ b` (or `a @ b.T`)."""
    with numba.objmode():
        out[...] = np.matmul(a, b.T if b_transposed else b)


@numba.njit(cache=True)
def _numpy_matvec(a, x, out):
    """`matvec` by numpy's `a @ x[:, None]`."""
    with numba.objmode():
        out[...] = np.matmul(a, x[:, None])[:, 0]


def _numpy_solve(a, bt, xt) -> int:
    """xt = np.linalg.solve(a, bt.T).T; 0, or 1 where numpy raises LinAlgError (a singular)."""
    try:
        xt[...] = np.linalg.solve(a, bt.T).T
    except np.linalg.LinAlgError:
        return 1
    return 0


@numba.njit(cache=True)
def _numpy_solve_transposed(a, bt, xt):
    """`solve_transposed` by numpy's `np.linalg.solve(a, bt.T)`."""
    with numba.objmode(info="int64"):
        info = _numpy_solve(a, bt, xt)
    return info


# ---- the backend's functions --------------------------------------------------------------------

matmul = _openblas_matmul if LIBRARY else _numpy_matmul
"""matmul(a, b, out, b_transposed): out = a @ b as numpy's matmul computes it, for a (m, n) and
out (m, p) with contiguous rows and b (n, p) with contiguous rows, or (`b_transposed`) b.T for such
a b (p, n): the transposed view of a C-ordered array (m, n, p > 1)."""
matvec = _openblas_matvec if LIBRARY else _numpy_matvec
"""matvec(a, x, out): out = a @ x[:, None] as numpy's matmul computes a matrix times a column: a
(m, n) with contiguous rows, x (n,) and out (m,) contiguous (m, n > 1)."""
solve_transposed = _openblas_solve_transposed if LIBRARY else _numpy_solve_transposed
"""solve_transposed(a, bt, xt): X = np.linalg.solve(a, B) with B = bt.T, written as xt = X.T: a
(n, n), bt and xt (k, n). Returns > 0 for a singular a (numpy raises LinAlgError then; dgesv's
info), else 0."""

_BACKEND_DEPENDENT = {matmul.py_func, matvec.py_func, solve_transposed.py_func}
"""The Python functions whose machine code depends on BACKEND: those above, and (added as they are
decorated) those calling one of them by a global name, directly or through another such."""


class _BackendCacheLocator(caching._CacheLocator):
    """numba's own cache location for a function, in the folder CACHE_FOLDER there, for a function
    that calls a backend-dependent one; numba asks it first (it wraps the locator numba would
    choose) and falls through to its own locators for every other function."""

    def __init__(self, locator):
        self._locator = locator

    def get_cache_path(self):
        return os.path.join(self._locator.get_cache_path(), CACHE_FOLDER)

    def get_source_stamp(self):
        return self._locator.get_source_stamp()

    def get_disambiguator(self):
        return self._locator.get_disambiguator()

    @classmethod
    def from_function(cls, py_func, py_file):
        called = (py_func.__globals__.get(name) for name in py_func.__code__.co_names)
        if not any(getattr(f, "py_func", None) in _BACKEND_DEPENDENT for f in called):
            return None
        for other in caching.CacheImpl._locator_classes:
            locator = None if other is cls else other.from_function(py_func, py_file)
            if locator is not None:
                self = cls(locator)
                try:
                    self.ensure_cache_path()
                except OSError:
                    return None
                _BACKEND_DEPENDENT.add(py_func)
                return self
        return None


caching.CacheImpl._locator_classes.insert(0, _BackendCacheLocator)


@numba.njit(cache=True)
def inverse(a, out):
    """out = np.linalg.inv(a) for a, out (n, n): numpy solves a X = I with `dgesv`. Returns > 0
    for a singular a (numpy raises LinAlgError then), else 0."""
    n = a.shape[0]
    xt = np.empty((n, n))
    info = solve_transposed(a, np.eye(n), xt)
    for i in range(n):
        for j in range(n):
            out[i, j] = xt[j, i]
    return info
