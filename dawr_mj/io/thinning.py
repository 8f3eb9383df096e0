"""Error-bounded thinning of sampled signals: which samples a viewer needs to draw them faithfully.

A recording sends time series to a viewer that draws straight lines between the samples it has
(rerun's time-series views) and 3D poses that it holds until the next sample (latest-at). At a
1 kHz plant rate most samples add nothing a person can see: a held pose or a smooth response is
drawn the same from a few of them. `keep_linear` and `keep_held` choose the samples to send so
that what the viewer draws stays within a stated tolerance of *every* sample:

- `keep_linear`: linear interpolation between kept samples is within `tolerance` of each
  dropped sample (the line a time-series view draws);
- `keep_held`: each dropped sample is within `tolerance` of the last kept one (what a latest-at
  query returns between samples).

Rows can share their samples (`groups`): rows drawn from one multi-series entity are sent at the
same times, so a block is accepted only where every row of its group is within its own tolerance,
and the bound holds for each row of the group (keeping the union of separately thinned rows would
not bound it: a sample added on a row's accepted chord may bend it by up to the tolerance).

The first and last samples are always kept, and so is each sample the caller names (`always`, for
example a series' largest and smallest value, so that the peak a metric reports is a sample the
viewer shows); kept samples are sent unchanged, and only samples that lie on (or within the
tolerance of) the drawn line are left out. A non-finite sample is never bridged: the blocks around
it split down to single samples.

The method is a bisection over aligned blocks of samples: a block is accepted when its interior
is within the tolerance of the approximation between its end points; otherwise it is halved,
down to single steps, which are always accepted. This is a top-down split like
Ramer-Douglas-Peucker's, but at fixed midpoints instead of the worst sample, so that rows can
share their blocks (`groups`). It keeps more samples than the optimal choice on curves, and the
bound holds all the same. It runs compiled (numba): a block's check stops at its first sample
out of the tolerance, where array operations over whole levels visited every sample of every
failing block once per level.
"""

from __future__ import annotations

import numba
import numpy as np

LARGEST_BLOCK = 64
"""Steps in the first blocks: a signal that never moves is sent as one sample per 256 steps (and
its last), so a viewer's latest-at query over a long still stretch stays cheap."""


def keep_linear(
    t: np.ndarray,
    values: np.ndarray,
    tolerance: np.ndarray | float,
    *,
    always: np.ndarray | None = None,
    groups: np.ndarray | None = None,
) -> np.ndarray:
    """Mask of the samples to keep so that the line through them is within `tolerance` of all.

    `t` (n,) increasing sample times, `values` (k, n) rows sampled at `t` (or (n,)), `tolerance`
    absolute, per row (k,) or one for all; `always` a mask like `values` of samples to keep
    whatever their distance. Returns a boolean mask shaped like `values`; with `groups` (k,) the
    group 0..G-1 of each row, one (G, n) mask per group, the samples all its rows are sent at.
    """
    return _keep(np.asarray(t, dtype=float), values, tolerance, always, held=False, groups=groups)


def keep_held(
    values: np.ndarray, tolerance: np.ndarray | float, *, always: np.ndarray | None = None
) -> np.ndarray:
    """Mask of the samples to keep so that each dropped one is within `tolerance` of the last kept.

    `values` (k, n) or (n,), `tolerance` absolute, per row (k,) or one for all; `always` as for
    `keep_linear`.
    """
    return _keep(None, values, tolerance, always, held=True)


def extremes(values: np.ndarray) -> np.ndarray:
    """Mask of each row's largest and smallest finite sample (the first of ties), for `always`."""
    v = np.atleast_2d(np.asarray(values, dtype=float))
    mask = np.zeros(v.shape, dtype=bool)
    if v.shape[1] == 0:
        return mask
    rows = np.arange(v.shape[0])
    nan = np.isnan(v)
    if nan.any():  # argmax and argmin would pick a NaN
        mask[rows, np.argmax(np.where(nan, -np.inf, v), axis=1)] = True
        mask[rows, np.argmin(np.where(nan, np.inf, v), axis=1)] = True
    else:
        mask[rows, np.argmax(v, axis=1)] = True
        mask[rows, np.argmin(v, axis=1)] = True
    return mask.reshape(np.shape(values))


def relative_tolerance(values: np.ndarray, fraction: float) -> np.ndarray:
    """`fraction` of each row's peak-to-peak range over its finite samples (0 for a constant row).

    Each row is kept faithful at its own scale: a compensator's small controller state, zoomed in
    on, is drawn as accurately as the uncompensated run's large one.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    finite = np.isfinite(values)
    if finite.all():
        high, low = values.max(axis=1, initial=-np.inf), values.min(axis=1, initial=np.inf)
    else:
        high = np.where(finite, values, -np.inf).max(axis=1, initial=-np.inf)
        low = np.where(finite, values, np.inf).min(axis=1, initial=np.inf)
    span = np.where(np.isfinite(high) & np.isfinite(low), high - low, 0.0)
    return fraction * span


def _keep(t: np.ndarray | None, values: np.ndarray, tolerance, always, *, held: bool, groups=None):
    values = np.asarray(values, dtype=float)
    single = values.ndim == 1 and groups is None
    v = np.ascontiguousarray(np.atleast_2d(values))
    rows_count, n = v.shape
    tol = np.ascontiguousarray(np.broadcast_to(np.asarray(tolerance, dtype=float), (rows_count,)))
    members = _members(groups, rows_count)
    # forced[g, i]: how many named samples group g has before sample i; a block holding one inside
    # it is split until that sample is a block end (a named sample of one row counts for its group)
    named = np.zeros((len(members), n), dtype=bool)
    if always is not None:
        always = np.vstack([np.atleast_2d(np.asarray(always, dtype=bool)), np.zeros((1, n), dtype=bool)])
        named = always[members].any(axis=1)
    forced = np.zeros((len(members), n + 1), dtype=np.int64)
    np.cumsum(named, axis=1, out=forced[:, 1:])
    size = LARGEST_BLOCK
    while size > 1 and size >= 2 * (n - 1):  # no block longer than the signal needs
        size //= 2
    keep = named.copy()
    if n:
        keep[:, [0, n - 1]] = True
    times = np.zeros(n) if t is None else np.ascontiguousarray(t, dtype=float)
    _bisect(times, v, tol, members, forced, size, held, keep)
    return keep[0] if single else keep


def _members(groups: np.ndarray | None, rows_count: int) -> np.ndarray:
    """(G, m) the rows of each group, padded with `rows_count` (no row)."""
    if groups is None:  # contiguous, as below: one compiled signature to load, not two
        return np.arange(rows_count).reshape(-1, 1)
    groups = np.asarray(groups, dtype=np.int64)
    count = int(groups.max(initial=-1)) + 1
    order = np.argsort(groups, kind="stable")
    sizes = np.bincount(groups, minlength=count)
    members = np.full((count, int(sizes.max(initial=0))), rows_count, dtype=np.int64)
    slot = np.arange(rows_count) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    members[groups[order], slot] = order
    return members


@numba.njit(cache=True)
def _within(t, v, tol, rows, start: int, end: int, held: bool) -> bool:
    """Whether every row of `rows` is within its tolerance on the block [start, end]. A NaN
    compares False, so a non-finite sample splits its blocks."""
    for r in rows:
        if r >= v.shape[0]:  # padding
            continue
        first, last, bound = v[r, start], v[r, end], tol[r]
        if held:  # the start's value holds until the end sample, which is kept and exact
            for i in range(start, end):
                if not abs(v[r, i] - first) <= bound:
                    return False
        else:
            span = t[end] - t[start]
            for i in range(start, end + 1):
                weight = (t[i] - t[start]) / span
                if not abs(v[r, i] - (first + (last - first) * weight)) <= bound:
                    return False
    return True


@numba.njit(cache=True)
def _bisect(t, v, tol, members, forced, size: int, held: bool, keep) -> None:
    """Mark in `keep` (groups, n) the ends of the accepted blocks: first the aligned blocks of
    `size` steps, each halved until it is within the tolerance for every row of its group (and
    holds no named sample inside), or a single step."""
    n = keep.shape[1]
    starts = np.empty(64, dtype=np.int64)  # a stack of blocks still to check: two per level at most
    sizes = np.empty(64, dtype=np.int64)
    for g in range(members.shape[0]):
        for top in range(0, n - 1, size):
            starts[0], sizes[0] = top, size
            depth = 1
            while depth:
                depth -= 1
                start, step = starts[depth], sizes[depth]
                end = min(start + step, n - 1)
                inside = forced[g, end] != forced[g, start + 1]  # a named sample strictly inside
                if step == 1 or (not inside and _within(t, v, tol, members[g], start, end, held)):
                    keep[g, start] = True
                    keep[g, end] = True
                    continue
                half = step // 2
                if start + half < end:  # a block cut short by the signal's end may have no second half
                    starts[depth], sizes[depth] = start + half, half
                    depth += 1
                starts[depth], sizes[depth] = start, half
                depth += 1
