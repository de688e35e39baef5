"""The SISO inverse's all-pole recursion (model/recursion.py) against scipy.signal.lfilter: the
same compiled filter reached without importing scipy.signal, so the same result bit for bit."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import scipy.signal

from ailc_mj.model import recursion
from ailc_mj.model.slider import SpringMassDamper


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_all_pole_equals_lfilter_bit_for_bit(order: int) -> None:
    rng = np.random.default_rng(order)
    assert recursion._linear_filter() is not None  # the fast path is the one under test
    for _ in range(200):
        roots = rng.uniform(-0.999, 0.999, size=order)
        b = np.poly(roots) * rng.uniform(1e-3, 1e3)  # stable: every pole inside the unit circle
        w = rng.normal(size=int(rng.integers(1, 3000))) * 10.0 ** rng.uniform(-8, 8)
        b_in = b.copy()
        assert np.array_equal(recursion.all_pole(b, w), scipy.signal.lfilter([1.0], b, w))
        assert np.array_equal(b, b_in)  # its coefficients are not normalized in place


def test_the_slider_inverse_is_the_lfilter_form() -> None:
    model = SpringMassDamper(mass=1.0).discretize([0.1, 0.2], 0.01)
    corr, b = model.inverse_filter
    z = np.sin(np.linspace(0.0, 7.0, 1000)) ** 3
    w = np.convolve(z, corr)[:1000] + np.diff(np.diff(z, prepend=0.0), prepend=0.0)
    assert np.array_equal(model.solve(z), scipy.signal.lfilter([1.0], b, w))


def test_without_the_private_filter_the_public_one_gives_the_same(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(7)
    b, w = np.array([2.0, -0.5, 0.1]), rng.normal(size=500)
    fast = recursion.all_pole(b, w)
    monkeypatch.setattr(recursion, "_linear_filter", lambda: None)
    assert np.array_equal(recursion.all_pole(b, w), fast)


def test_the_slider_inverse_does_not_import_scipy_signal() -> None:
    code = (
        "import sys, numpy as np\n"
        "from ailc_mj.model.slider import SpringMassDamper\n"
        "m = SpringMassDamper(mass=1.0).discretize([0.1, 0.2], 0.01)\n"
        "m.solve(np.ones(100))\n"
        "print('scipy.signal' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
