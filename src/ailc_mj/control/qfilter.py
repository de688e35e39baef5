"""The zero-phase Q-filter: forward-backward Butterworth low-pass as an exact linear operator.

Why: the paper's gain ``Ghat^-1`` has its pole at the model's sampling zero near ``z = -1``,
so it amplifies noise and model mismatch near the Nyquist frequency without bound (and
with a wrong model the iteration matrix gains more than one there, trial after trial).
Practical ILC therefore filters the updated input, ``U_(k+1) = Q (U_k + L e_k)``, with a
zero-phase low-pass ``Q``: learning is restricted to the band below the cutoff, where the
model is trusted; above it the input is not learned (and the error there is not removed).

What ``Q`` is, exactly. Two edge treatments are offered (``padding``):

``"zero"`` (default): forward then backward filtering from the zero state, i.e. the input
is taken as zero before and after the trial, which is what the plant physically sees. Then
``Q = J F J F = F^T F`` (``F`` the lower-triangular Toeplitz matrix of the causal filter,
``J`` the reversal, ``F^T = J F J``): symmetric positive semi-definite with
``||Q||_2 <= max |H| = 1``, so ``sigma_max(M) <= sigma_max(I - L G)`` and the filter never
amplifies anything, at the edges included. The price: an input that must be large at the
very first or last samples is attenuated there (use a reference consistent with ``x0``).

``"odd"``: :func:`scipy.signal.sosfiltfilt` with ``padtype="odd"`` (scipy's default):

1. extend ``v`` (N,) by ``p`` samples at each end by odd reflection about the end values,
   ``P v = [2 v_0 - v_p .. 2 v_0 - v_1, v, 2 v_(N-1) - v_(N-2) .. ]`` (keeps value and slope
   at the edges, so a trial that starts or ends with a steep input is not pulled to zero);
2. filter forward with the Butterworth sections, started in the steady state of the first
   sample: ``A v = F v + g v_0`` (``F`` the lower-triangular Toeplitz matrix of the causal
   filter, ``g`` the free response from the steady-state initial condition ``zi``);
3. filter the result backward the same way, ``B = J A J`` (``J`` the reversal);
4. keep the middle N samples, ``S``.

Measured on this plant (scripts/noise_study.py): with "odd" the extension turns the large
Nyquist-frequency input that ``Ghat^-1`` builds from noise into a low-frequency pulse at the
trial start (the reflection about a noisy end value), which excites the lightly damped
plant for the whole trial; ``rho(Q)`` exceeds 1 (about 1.013 at N = 1000, 5 Hz) and
``||Q||_2`` is about 1.5. Hence the default "zero".

A limit that no edge treatment removed (measured, scripts/noise_study.py): with sensor noise,
``Ghat^-1 e`` contains a Nyquist-frequency component whose envelope is a random walk
(the inverse system's pole is the sampling zero, -0.99987 at dt = 0.01 s), starting
abruptly at the first sample. Filtering that abrupt start leaves a small low-frequency
pulse at the trial start (about 0.1 N at a 10 Hz cutoff), and this plant's gain near its
0.2 rad/s resonance (about 125 m/N) turns it into a tracking error of about 1e-3 m over the
whole trial, new every trial. The Q-filter keeps the input bounded, but the error does
not reach the noise floor; the norm-optimal law, which does not invert the sampling zero,
does (see the noise study).

For "odd", ``Q = S B A P``, a linear operator (every step is linear in ``v``), and its transpose,
which the convergence certificate needs for ``M^T``, is
``Q^T = P^T A^T B^T S^T`` with ``A^T w = F^T w + e_0 (g . w)`` and ``F^T = J F J``
(``F`` is Toeplitz). All of it is O(N): no N x N matrix is formed. In the interior, away
from the edges, ``Q`` acts as the squared magnitude ``|H(e^{jw})|^2`` of the one-way filter
(zero phase, attenuation doubled in dB); the edges differ, which is why the certificate
uses this operator itself rather than ``|H|^2``.

Units: ``cutoff_hz`` in Hz (the -6 dB point of ``|H|^2``, i.e. the -3 dB point of the
one-way Butterworth), must lie below the Nyquist frequency ``1 / (2 dt)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._choices import QPadding, names
from .._types import Array

PADDINGS: tuple[str, ...] = names(QPadding)


@dataclass(frozen=True, eq=False)
class ZeroPhaseLowPass:
    """Forward-backward Butterworth low-pass ``Q`` on trials sampled at ``dt``.

    Attributes:
      cutoff_hz: cutoff frequency, Hz, ``0 < cutoff_hz < 1 / (2 dt)``.
      dt: sample period, s.
      order: Butterworth order of the one-way filter (>= 1); ``Q`` has twice the roll-off.
      padding: "zero" (``Q = F^T F``) or "odd" (scipy's sosfiltfilt); see the module docstring.
      padlen: samples of odd extension at each end ("odd" only); None: scipy's default
        ``3 (2 sections + 1)``. Clipped to ``N - 1`` for short trials.
    """

    cutoff_hz: float
    dt: float
    order: int = 2
    padding: QPadding = "zero"
    padlen: int | None = None
    sos: Array = field(init=False, repr=False)
    _zi: Array = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.dt, (int, float)) and math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive number of seconds, got {self.dt!r}")
        nyquist = 0.5 / self.dt
        if not (
            isinstance(self.cutoff_hz, (int, float))
            and math.isfinite(self.cutoff_hz)
            and 0.0 < self.cutoff_hz < nyquist
        ):
            raise ValueError(
                f"q_cutoff_hz must lie in (0, {nyquist:g}) Hz (below the Nyquist frequency at dt = {self.dt:g} s), "
                f"got {self.cutoff_hz!r}"
            )
        if isinstance(self.order, bool) or not isinstance(self.order, int) or self.order < 1:
            raise ValueError(f"q_order must be an integer >= 1, got {self.order!r}")
        if self.padding not in PADDINGS:
            raise ValueError(f"q_padding must be one of {list(PADDINGS)}, got {self.padding!r}")
        if self.padlen is not None and (not isinstance(self.padlen, int) or self.padlen < 0):
            raise ValueError(f"padlen must be a non-negative integer or None, got {self.padlen!r}")
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        sos = scipy.signal.butter(self.order, self.cutoff_hz, btype="low", output="sos", fs=1.0 / self.dt)
        object.__setattr__(self, "sos", sos)
        object.__setattr__(self, "_zi", scipy.signal.sosfilt_zi(sos))

    def pad(self, n: int) -> int:
        """Samples of extension used on a trial of ``n`` samples (scipy's rule, at most n - 1)."""
        if self.padding == "zero":
            return 0
        default = 3 * (2 * self.sos.shape[0] + 1)
        return min(default if self.padlen is None else self.padlen, n - 1)

    # --- the pieces of Q = S B A P and their transposes ------------------------------
    def _free(self, m: int) -> Array:
        """``g`` (m,): the filter's response to zero input from the initial state ``zi``."""
        if self.padding == "zero":
            return np.zeros(m)
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        g: Array = scipy.signal.sosfilt(self.sos, np.zeros(m), zi=self._zi)[0]
        return g

    def _forward(self, x: Array, g: Array) -> Array:
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        y: Array = scipy.signal.sosfilt(self.sos, x) + g * x[0]
        return y

    def _forward_t(self, w: Array, g: Array) -> Array:
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        out: Array = scipy.signal.sosfilt(self.sos, w[::-1])[::-1]
        out[0] += np.einsum("i,i->", g, w)  # not BLAS ddot: threaded OpenBLAS took ms under load
        return out

    @staticmethod
    def _extend(v: Array, p: int) -> Array:
        if p == 0:
            return v.copy()
        return np.concatenate([2.0 * v[0] - v[p:0:-1], v, 2.0 * v[-1] - v[-2 : -(p + 2) : -1]])

    @staticmethod
    def _extend_t(w: Array, n: int, p: int) -> Array:
        v = w[p : p + n].copy()
        if p == 0:
            return v
        left, right = w[:p], w[p + n :]
        v[0] += 2.0 * left.sum()
        v[p:0:-1] -= left  # ext[j] = 2 v_0 - v_(p-j)
        v[-1] += 2.0 * right.sum()
        v[-2 : -(p + 2) : -1] -= right  # ext[N+p+j] = 2 v_(N-1) - v_(N-2-j)
        return v

    def apply(self, v: ArrayLike) -> Array:
        """``Q v`` (N,). With "odd": ``scipy.signal.sosfiltfilt(sos, v, padtype="odd", padlen=pad(N))``."""
        v = np.asarray(v, dtype=np.float64)
        n = v.shape[0]
        p = self.pad(n)
        ext = self._extend(v, p)
        g = self._free(ext.shape[0])
        y = self._forward(ext, g)
        y = self._forward(y[::-1], g)[::-1]
        return y[p : p + n].copy()

    def apply_transpose(self, v: ArrayLike) -> Array:
        """``Q^T v`` (N,) = ``P^T A^T J A^T J S^T v``, O(N)."""
        v = np.asarray(v, dtype=np.float64)
        n = v.shape[0]
        p = self.pad(n)
        m = n + 2 * p
        g = self._free(m)
        w = np.zeros(m)
        w[p : p + n] = v
        w = self._forward_t(w[::-1], g)[::-1]  # B^T = J A^T J
        w = self._forward_t(w, g)
        return self._extend_t(w, n, p)

    def gain(self, freq_hz: ArrayLike) -> Array:
        """``|H(f)|^2``: the interior (zero-phase) gain of ``Q`` at ``freq_hz``."""
        import scipy.signal  # lazily: 0.4-1.4 s to import, and most runs never need it

        _, h = scipy.signal.sosfreqz(self.sos, worN=np.atleast_1d(np.asarray(freq_hz, float)), fs=1.0 / self.dt)
        gain: Array = np.abs(h) ** 2
        return gain
