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

The method is a bisection over aligned blocks of samples, vectorised over rows and blocks: a
block is accepted when its interior is within the tolerance of the approximation between its
end points; otherwise it is halved, down to single steps, which are always accepted. This is a
top-down split like Ramer-Douglas-Peucker's, but at fixed midpoints instead of the worst sample,
so that each level is a few array operations over all rows at once. It keeps more samples than
the optimal choice on curves, and the bound holds all the same.
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import as_strided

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
    mask[rows, np.argmax(np.where(np.isnan(v), -np.inf, v), axis=1)] = True
    mask[rows, np.argmin(np.where(np.isnan(v), np.inf, v), axis=1)] = True
    return mask.reshape(np.shape(values))


def relative_tolerance(values: np.ndarray, fraction: float) -> np.ndarray:
    """`fraction` of each row's peak-to-peak range over its finite samples (0 for a constant row).

    Each row is kept faithful at its own scale: a compensator's small controller state, zoomed in
    on, is drawn as accurately as the uncompensated run's large one.
    """
    values = np.atleast_2d(np.asarray(values, dtype=float))
    finite = np.isfinite(values)
    high = np.where(finite, values, -np.inf).max(axis=1, initial=-np.inf)
    low = np.where(finite, values, np.inf).min(axis=1, initial=np.inf)
    span = np.where(np.isfinite(high) & np.isfinite(low), high - low, 0.0)
    return fraction * span


def _keep(t: np.ndarray | None, values: np.ndarray, tolerance, always, *, held: bool, groups=None) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):  # a non-finite sample splits its blocks
        return _bisect(t, values, tolerance, always, held=held, groups=groups)


def _members(groups: np.ndarray | None, rows_count: int) -> np.ndarray:
    """(G, m) the rows of each group, padded with `rows_count` (a row that is always within)."""
    if groups is None:
        return np.arange(rows_count)[:, None]
    groups = np.asarray(groups, dtype=np.int64)
    count = int(groups.max(initial=-1)) + 1
    order = np.argsort(groups, kind="stable")
    sizes = np.bincount(groups, minlength=count)
    members = np.full((count, int(sizes.max(initial=0))), rows_count, dtype=np.int64)
    slot = np.arange(rows_count) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    members[groups[order], slot] = order
    return members


def _bisect(t: np.ndarray | None, values: np.ndarray, tolerance, always, *, held: bool, groups=None) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    single = values.ndim == 1 and groups is None
    v = np.atleast_2d(values)
    rows_count, n = v.shape
    tol = np.broadcast_to(np.asarray(tolerance, dtype=float), (rows_count,))
    members = _members(groups, rows_count)
    if (members == rows_count).any():  # the padding row: zero, and nothing it holds is too far
        v_padded = np.vstack([v, np.zeros((1, n))])
        tol_padded = np.append(tol, np.inf)
    else:
        v_padded, tol_padded = v, tol
    keep = np.zeros((len(members), n), dtype=bool)
    if n:
        keep[:, [0, n - 1]] = True
    forced = None
    if always is not None:
        always = np.atleast_2d(np.asarray(always, dtype=bool))
        if groups is not None:  # a named sample of one row is sent for its whole group
            always = np.vstack([always, np.zeros((1, n), dtype=bool)])[members].any(axis=1)
        keep |= always
        # forced[g, i]: how many named samples group g has before sample i; a block holding one
        # inside it is split until that sample is a block end
        forced = np.zeros((len(members), n + 1), dtype=np.int64)
        np.cumsum(always, axis=1, out=forced[:, 1:])
    size = LARGEST_BLOCK
    while size > 1 and size >= 2 * (n - 1):  # no block longer than the signal needs
        size //= 2

    def level(rows: np.ndarray, starts: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
        """Accept the blocks [start, start + size] (`rows`: of these groups) within the tolerance;
        return the others' halves."""
        ends = np.minimum(starts + size, n - 1)
        if size == 1:  # a single step: both ends are samples, nothing lies between
            keep[rows, starts] = True
            keep[rows, ends] = True
            return rows[:0], starts[:0]
        # samples start..end of each block; past the signal's end the index repeats the last one
        index = np.minimum(starts[:, None] + np.arange(size + 1), ends[:, None])[:, None, :]
        block = v_padded[members[rows][:, :, None], index]  # (blocks, group's rows, samples)
        if held:
            # the start's value holds until the end sample, which is kept and exact
            error = np.where(index < ends[:, None, None], np.abs(block - block[:, :, :1]), 0.0)
        else:
            times = t[index]
            span = times[:, :, -1:] - times[:, :, :1]
            slope = (block[:, :, -1:] - block[:, :, :1]) / span
            error = np.abs(block - (block[:, :, :1] + slope * (times - times[:, :, :1])))
        # NaN compares False: it splits
        accepted = np.all(error <= tol_padded[members[rows]][:, :, None], axis=(1, 2))
        if forced is not None:
            accepted &= forced[rows, ends] == forced[rows, starts + 1]  # none strictly inside
        keep[rows[accepted], starts[accepted]] = True
        keep[rows[accepted], ends[accepted]] = True
        return _halves(rows[~accepted], starts[~accepted], ends[~accepted], size // 2)

    # The first level's whole blocks, every row at once on strided views (no copies: this level
    # looks at every sample); the blocks past them, and what fails, go level by level.
    whole = max(n - 1, 0) // size
    rows, starts = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if whole and size > 1:
        accepted = _whole_blocks(v, t, tol, size, whole, held=held)
        if groups is not None:  # a group's block is accepted where all its rows' are
            accepted = np.vstack([accepted, np.ones((1, whole), dtype=bool)])[members].all(axis=1)
        if forced is not None:
            j = np.arange(whole)
            accepted &= forced[:, (j + 1) * size] == forced[:, j * size + 1]  # none strictly inside
        r, j = np.nonzero(accepted)
        keep[r, j * size] = True
        keep[r, (j + 1) * size] = True
        r, j = np.nonzero(~accepted)
        rows, starts = _halves(r, j * size, (j + 1) * size, size // 2)
        whole_end = whole * size
    else:
        whole_end = 0
    tail = np.arange(whole_end, max(n - 1, 0), size)
    every_row = np.repeat(np.arange(len(members)), len(tail))
    tail_rows, tail_starts = level(every_row, np.tile(tail, len(members)), size)
    if size > 1:
        rows, starts = np.concatenate([rows, tail_rows]), np.concatenate([starts, tail_starts])
        size //= 2
    while rows.size:
        rows, starts = level(rows, starts, size)
        size //= 2
    return keep[0] if single else keep


def _halves(rows: np.ndarray, starts: np.ndarray, ends: np.ndarray, half: int):
    """The halves of blocks [start, end] of `2 * half` steps; one cut short by the signal's end may
    have no second half."""
    second = starts + half < ends
    return np.concatenate([rows, rows[second]]), np.concatenate([starts, starts[second] + half])


def _whole_blocks(v, t, tol, size: int, count: int, *, held: bool) -> np.ndarray:
    """(rows, count) mask: whether block j = [j size, (j + 1) size] of each row is within the
    tolerance, on strided views of `v` and `t`."""
    rows = v.shape[0]
    row_step, step = v.strides
    blocks = as_strided(v, shape=(rows, count, size + 1), strides=(row_step, size * step, step))
    first, last = blocks[:, :, :1], blocks[:, :, -1:]
    if held:
        error = np.abs(blocks[:, :, :-1] - first)
    else:
        times = as_strided(t, shape=(count, size + 1), strides=(size * t.strides[0], t.strides[0]))
        weight = (times - times[:, :1]) / (times[:, -1:] - times[:, :1])  # the same for every row
        error = np.abs(blocks - (first + (last - first) * weight))
    return error.max(axis=2) <= tol[:, None]  # a NaN makes the max NaN: the block splits
