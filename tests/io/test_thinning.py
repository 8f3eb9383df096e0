"""Thinning for the viewer: what it keeps draws every sample within the tolerance, by construction.

The oracle is the definition itself: rebuild the line (or the held value) from the kept samples
and measure its distance from every sample.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dawr_mj.io.thinning import extremes, keep_held, keep_linear, relative_tolerance


def drawn_linear(t, v, keep):
    return np.interp(t, t[keep], v[keep])


def drawn_held(v, keep):
    index = np.flatnonzero(keep)
    return v[index[np.searchsorted(index, np.arange(len(v)), side="right") - 1]]


def _signal(draw_seed: int, n: int, kind: str) -> np.ndarray:
    rng = np.random.default_rng(draw_seed)
    t = np.arange(n) * 1e-3
    if kind == "smooth":
        return np.sin(2 * np.pi * rng.uniform(0.1, 5) * t) * rng.uniform(0.1, 10)
    if kind == "steps":
        return np.repeat(rng.normal(size=n // 50 + 1), 50)[:n]
    if kind == "chatter":
        v = np.where(np.arange(n) % 2 == 0, 1.0, -1.0) * (rng.uniform(size=n) < 0.3) + 0.01 * t
        return np.cumsum(rng.normal(size=n)) * 1e-3 + v
    return rng.normal(size=n)  # noise


signals = st.tuples(
    st.integers(0, 2**31), st.integers(1, 3000), st.sampled_from(["smooth", "steps", "chatter", "noise"]),
    st.sampled_from([0.0, 1e-6, 1e-4, 1e-2, 0.3]),
)


@settings(max_examples=150, deadline=None)
@given(signals)
def test_the_line_through_the_kept_samples_is_within_the_tolerance_of_every_sample(case):
    seed, n, kind, fraction = case
    v = _signal(seed, n, kind)
    t = np.arange(n) * 1e-3
    tolerance = relative_tolerance(v, fraction)[0]
    keep = keep_linear(t, v, tolerance)
    assert keep[0] and keep[-1]
    slack = 1e-12 * max(1.0, np.abs(v).max())  # np.interp's rounding, not the thinning's
    assert np.abs(drawn_linear(t, v, keep) - v).max() <= tolerance + slack


@settings(max_examples=150, deadline=None)
@given(signals)
def test_the_held_value_is_within_the_tolerance_of_every_sample(case):
    seed, n, kind, fraction = case
    v = _signal(seed, n, kind)
    tolerance = relative_tolerance(v, fraction)[0]
    keep = keep_held(v, tolerance)
    assert keep[0] and keep[-1]
    assert np.abs(drawn_held(v, keep) - v).max() <= tolerance


@settings(max_examples=60, deadline=None)
@given(signals, st.integers(0, 2**31))
def test_named_samples_are_kept_and_the_bound_still_holds(case, seed):
    _, n, kind, fraction = case
    v = _signal(seed, n, kind)
    t = np.arange(n) * 1e-3
    always = np.random.default_rng(seed).uniform(size=n) < 0.01
    always |= extremes(v)
    tolerance = relative_tolerance(v, fraction)[0]
    linear, held = keep_linear(t, v, tolerance, always=always), keep_held(v, tolerance, always=always)
    for keep, shown in ((linear, drawn_linear(t, v, linear)), (held, drawn_held(v, held))):
        assert keep[always].all()
        assert np.abs(shown - v).max() <= tolerance + 1e-12 * max(1.0, np.abs(v).max())


def test_rows_are_thinned_each_at_their_own_tolerance():
    """Rows of one call are independent: the same row gives the same mask alone and in company."""
    t = np.arange(2000) * 1e-3
    walk = np.cumsum(np.random.default_rng(1).normal(size=2000))
    rows = np.vstack([np.sin(3 * t), np.zeros_like(t), walk])
    tolerance = relative_tolerance(rows, 1e-3)
    together = keep_linear(t, rows, tolerance)
    for i, row in enumerate(rows):
        np.testing.assert_array_equal(together[i], keep_linear(t, row, tolerance[i]))
    assert together[1].sum() < 40  # a flat row: one sample per largest block and its last
    assert together[2].sum() > 1000  # a random walk at a thousandth of its range: most samples


def test_a_straight_line_at_zero_tolerance_keeps_block_ends_only():
    t = np.arange(1001) * 1e-3
    keep = keep_linear(t, 2.0 * t - 1.0, 0.0)
    assert keep[0] and keep[-1] and keep.sum() <= 1000 / 64 + 2


def test_non_finite_samples_are_never_bridged():
    t = np.arange(500) * 1e-3
    v = np.sin(t)
    v[200] = np.nan
    v[300] = np.inf
    keep = keep_linear(t, v, 0.1)
    assert keep[[199, 200, 201, 299, 300, 301]].all()
    held = keep_held(v, 0.1)
    assert held[[200, 201, 300, 301]].all()


def test_relative_tolerance_ignores_non_finite_samples_and_is_zero_for_constants():
    rows = [[0.0, np.nan, 2.0, np.inf], [5.0, 5.0, 5.0, 5.0]]
    np.testing.assert_allclose(relative_tolerance(rows, 0.5), [1.0, 0.0])
    np.testing.assert_array_equal(relative_tolerance(np.full((1, 3), np.nan), 0.5), [0.0])


@pytest.mark.parametrize("n", [0, 1, 2, 3, 64, 65, 257])
def test_short_signals(n):
    t = np.arange(n) * 1.0
    v = np.random.default_rng(n).normal(size=n)
    keep = keep_linear(t, v, 0.0)
    assert keep.shape == (n,)
    if n:
        assert keep[0] and keep[-1]
        np.testing.assert_allclose(drawn_linear(t, v, keep), v, atol=1e-12)
