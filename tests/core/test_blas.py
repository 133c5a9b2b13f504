"""core.blas: the BLAS thread pin (read back through threadpoolctl), its setting, and that the
batch math gives the same numbers pinned as on numpy's own thread count (to float32 rounding)."""

from __future__ import annotations

import numpy as np
import pytest
from sinewy.core import blas
from sinewy.core.app import App
from sinewy.core.math import quat_mul, quat_normalize, trs_compose, world_matrices
from threadpoolctl import threadpool_info, threadpool_limits


def _blas_threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


@pytest.fixture
def unpinned(monkeypatch):
    """A process whose BLAS runs 2 threads and that sinewy has not pinned; restored after."""
    monkeypatch.setattr(blas, "_pinned", None)
    with threadpool_limits(limits=2, user_api="blas"):
        yield


@pytest.mark.parametrize(("raw", "want"), [("", 1), ("1", 1), ("3", 3), (" 2 ", 2),
                                           ("keep", None), ("KEEP", None)])
def test_setting(raw: str, want: int | None) -> None:
    assert blas.configured_threads({blas.ENV: raw} if raw else {}) == want


@pytest.mark.parametrize("raw", ["0", "-1", "two", "1.5"])
def test_a_bad_setting_warns_in_one_line_and_pins_one(raw: str) -> None:
    with pytest.warns(RuntimeWarning, match=rf"SINEWY_BLAS_THREADS='{raw}': expected"):
        assert blas.configured_threads({blas.ENV: raw}) == 1


def test_the_app_pins_blas_to_one_thread(unpinned, monkeypatch) -> None:
    monkeypatch.delenv(blas.ENV, raising=False)
    assert _blas_threads() == {2}
    App(headless=True)
    assert _blas_threads() == {1}


def test_keep_leaves_blas_alone_and_a_count_is_applied(unpinned, monkeypatch) -> None:
    monkeypatch.setenv(blas.ENV, "keep")
    assert blas.pin_blas_threads() is None
    assert _blas_threads() == {2}
    monkeypatch.setenv(blas.ENV, "3")
    assert blas.pin_blas_threads() == 3
    assert _blas_threads() == {3}
    with pytest.raises(ValueError, match="expected a whole number >= 1, got 0"):
        blas.pin_blas_threads(0)


def _math_results() -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    n = 40_000  # large enough for OpenBLAS to split the products between threads
    t = rng.normal(size=(n, 3)).astype(np.float32)
    q = quat_normalize(rng.normal(size=(n, 4)).astype(np.float32))
    s = rng.uniform(0.5, 2.0, (n, 3)).astype(np.float32)
    local = trs_compose(t, q, s)
    parents = np.array([-1, 0, 1, 1, 3], np.int32)
    levels = np.array([[0, 1], [1, 2], [2, 4], [4, 5]], np.int32)
    world = world_matrices(local.reshape(-1, 5, 4, 4), parents, levels)
    return [local, world, quat_mul(q, q[::-1].copy()), trs_compose(t.astype(np.float64), q, s)]


def test_pinning_changes_no_result(unpinned) -> None:
    """Equal to float32 rounding (OpenBLAS sums a row's few products in another order on the
    blocks it splits between threads), and exactly reproducible once pinned."""
    two = _math_results()
    blas.pin_blas_threads(1)
    assert _blas_threads() == {1}
    one = _math_results()
    for a, b in zip(one, two, strict=True):
        eps = np.finfo(a.dtype).eps
        np.testing.assert_allclose(a, b, rtol=0, atol=8 * eps * float(np.abs(b).max()))
    for a, again in zip(one, _math_results(), strict=True):
        np.testing.assert_array_equal(a, again)


def test_pinning_before_numpy_is_imported_still_pins_it() -> None:
    """A program (or bench/_common.py) that pins first and imports numpy after."""
    import subprocess
    import sys

    code = ("from sinewy.core.blas import pin_blas_threads; pin_blas_threads(1); "
            "from threadpoolctl import threadpool_info; "
            "print({lib['num_threads'] for lib in threadpool_info() if lib['user_api'] == 'blas'})")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=60)
    assert done.stdout.strip() == "{1}"
