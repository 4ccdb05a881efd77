"""Zero-phase low-pass Q-filter for the learning update.

A Butterworth filter in second-order sections applied forward and backward (what
``scipy.signal.sosfiltfilt`` does): no phase lag, magnitude |Q(e^{jω})|², which is what a
convergence check must use. Second-order sections keep every order the schema accepts
(1 … :data:`MAX_ORDER`) numerically stable; the transfer-function (b, a) form of a 6th-order
filter at 0.4 Hz / 1 kHz already has a pole outside the unit circle (modulus 1.0017).

The edges: the signal is extended by its mirror image (``padtype="even"``) over N − 1 samples,
the longest extension there is. Short odd padding (filtfilt's default of a few samples) makes the
edges amplify: on 3001 samples the lifted filter matrix has a 2-norm of 4.87 at 4 Hz and 16.1 at
0.4 Hz. The long even extension gives 1.0003 and 1.0001 (Gustafsson's initial conditions, which
need the (b, a) form, gave 1.0039 and 1.0105).

The design (:func:`butterworth_sos`) and the filter (:func:`_sosfiltfilt`) are written here rather
than taken from ``scipy.signal``: importing ``scipy.signal`` costs 2.2 s (scipy 1.17 rewrites the
docstrings of its array-API functions and imports ``scipy.stats``), two thirds of the start of every
``flexilc`` process that uses a Q-filter, for about 40 lines of arithmetic. Both are checked against
``scipy.signal.butter`` and ``sosfiltfilt`` (``tests/learners/test_q_filter.py``, to 1e-12).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached

#: Highest Butterworth order of one pass.
MAX_ORDER = 12


def butterworth_sos(order: int, wn: float) -> np.ndarray:
    """Digital Butterworth low-pass in second-order sections, computed as ``scipy.signal.butter(order,
    wn, output="sos")`` computes it (the same coefficients to the last bit).

    The analog prototype's poles s_m = −exp(iπm/(2·order)), m = 1 − order, 3 − order, …, order − 1,
    scaled to the pre-warped cut-off ω_a = 4 tan(πwn/2) (sample rate 2), mapped by the bilinear
    transform z = (4 + s)/(4 − s); every zero at z = −1; the gain ω_a^order / Π(4 − s_m) makes
    H(1) = 1. Sections are filled from the last: the remaining pole nearest the unit circle with its
    conjugate (or, for odd orders, the real pole with an added pole at 0) and the zeros nearest it
    (odd orders add a zero at 0 too); the gain goes into the first section's b.

    Parameters
    ----------
    order : int
        Number of poles, ≥ 1.
    wn : float
        Cut-off as a fraction of the Nyquist frequency, 0 < wn < 1.

    Returns
    -------
    sos : ndarray, shape (ceil(order / 2), 6)
        Rows [b0, b1, b2, 1, a1, a2].
    """
    warped = 4.0 * np.tan(np.pi * wn / 2.0)
    s = warped * -np.exp(1j * np.pi * np.arange(1 - order, order, 2) / (2 * order))
    z = (4.0 + s) / (4.0 - s)
    gain = warped ** order * np.real(1.0 / np.prod(4.0 - s))
    poles = list(z[z.imag > 0]) + [complex(z[np.argmin(np.abs(z.imag))].real), 0j][:2 * (order % 2)]
    zeros = [-1.0] * order + [0.0] * (order % 2)
    sos = np.zeros(((order + 1) // 2, 6))
    for row in range(len(sos) - 1, -1, -1):
        p1 = poles.pop(int(np.argmin([abs(1 - abs(p)) for p in poles])))
        p2 = p1.conjugate() if p1.imag else poles.pop(int(np.argmin([abs(1 - abs(p)) for p in poles])))
        pair = [zeros.pop(int(np.argmin([abs(q - p1) for q in zeros]))) for _ in range(2)]
        sos[row] = np.concatenate([np.poly(pair), np.poly([p1, p2]).real])
    sos[0, :3] *= gain
    return sos


def _initial_state(sos: np.ndarray) -> np.ndarray:
    """The sections' states (n_sections, 2) at rest under a unit step (``scipy.signal.sosfilt_zi``): each
    solves zi = A·zi + B for its companion matrix A, scaled by the DC gain of the sections before it."""
    zi = np.empty((len(sos), 2))
    scale = 1.0
    for row, (b, a) in enumerate(zip(sos[:, :3], sos[:, 3:], strict=True)):
        i_minus_a = np.eye(2) - np.array([[-a[1], -a[2]], [1.0, 0.0]]).T
        zi[row] = scale * np.linalg.solve(i_minus_a, b[1:] - a[1:] * b[0])
        scale *= b.sum() / a.sum()
    return zi


@njit_cached()
def _sosfilt(sos, zi_unit, x, backward, stop):  # pragma: no cover - compiled
    """Direct-form-II-transposed sections along axis 0 of ``x`` (M, C), in place, from the first sample to the
    last (``backward``: from the last down to sample ``stop``, as on the reversed signal, the samples before
    ``stop`` left as they are); column c starts from ``zi_unit · x[start, c]``, the rest state for its first
    sample (``scipy.signal.sosfilt``). The columns advance together, sample by sample, so that their
    recursions overlap in the processor."""
    m, columns = x.shape
    zi = np.empty((sos.shape[0], 2, columns))
    start = m - 1 if backward else 0
    for c in range(columns):
        for s in range(sos.shape[0]):
            zi[s, 0, c] = zi_unit[s, 0] * x[start, c]
            zi[s, 1, c] = zi_unit[s, 1] * x[start, c]
    for i in range(m - stop if backward else m):
        n = m - 1 - i if backward else i
        for c in range(columns):
            cur = x[n, c]
            for s in range(sos.shape[0]):
                new = sos[s, 0] * cur + zi[s, 0, c]
                zi[s, 0, c] = sos[s, 1] * cur - sos[s, 4] * new + zi[s, 1, c]
                zi[s, 1, c] = sos[s, 2] * cur - sos[s, 5] * new
                cur = new
            x[n, c] = cur


@njit_cached()
def _sosfiltfilt(sos, zi_unit, x):  # pragma: no cover - compiled
    """Forward–backward ``sos`` along axis 0 of ``x`` (N, C), N ≥ 2, on the even extension of N − 1
    samples at each end (``scipy.signal.sosfiltfilt(sos, x, axis=0, padtype="even", padlen=N - 1)``):
    one extended copy filtered in place forward, then backward down to the first sample kept (the
    backward pass over the left extension only makes samples the result drops)."""
    n = x.shape[0]
    ext = np.empty((3 * n - 2, x.shape[1]))
    for i in range(n - 1):
        ext[i] = x[n - 1 - i]
        ext[2 * n - 1 + i] = x[n - 2 - i]
    ext[n - 1:2 * n - 1] = x
    _sosfilt(sos, zi_unit, ext, False, 0)
    _sosfilt(sos, zi_unit, ext, True, n - 1)
    return ext[n - 1:2 * n - 1].copy()


@njit_cached()
def _sosfiltfilt_adjoint(sos, zi_unit, y):  # pragma: no cover - compiled
    """𝒬ᵀ y for the 𝒬 of :func:`_sosfiltfilt`, along axis 0 of ``y`` (N, C), in O(N): its transpose taken
    factor by factor. With L = 3N − 2, 𝒬 = C R F R F E: E the even extension (L × N), F the forward pass,
    F = T + r e₀ᵀ (T the cascade from rest, lower-triangular Toeplitz; r (L,) the cascade's response to
    no input from the rest state ``zi_unit``, scaled by the first sample), R the time reversal, C the
    crop of the N samples kept. As Tᵀ = R T R, 𝒬ᵀ = Eᵀ (R T R + e₀ rᵀ)(T + e_{L−1} rᵀ R) Cᵀ: a pass
    from rest forward, one backward, each plus one inner product with r, then the extension folded back."""
    n, columns = y.shape
    length = 3 * n - 2
    rest = np.zeros_like(zi_unit)
    r = np.zeros((length, 1))  # the response to a unit first sample from zi_unit, minus the one from rest
    r[0, 0] = 1.0
    impulse = r.copy()
    _sosfilt(sos, zi_unit, r, False, 0)
    _sosfilt(sos, rest, impulse, False, 0)
    d = np.zeros((length, columns))  # Cᵀ y
    d[n - 1:2 * n - 1] = y
    last = np.zeros(columns)  # r · R Cᵀ y
    for c in range(columns):
        for i in range(n):
            last[c] += (r[2 * n - 2 - i, 0] - impulse[2 * n - 2 - i, 0]) * y[i, c]
    _sosfilt(sos, rest, d, False, 0)
    for c in range(columns):
        d[length - 1, c] += last[c]
    first = np.zeros(columns)  # r · d, before the backward pass
    for c in range(columns):
        for i in range(length):
            first[c] += (r[i, 0] - impulse[i, 0]) * d[i, c]
    _sosfilt(sos, rest, d, True, 0)
    for c in range(columns):
        d[0, c] += first[c]
    out = d[n - 1:2 * n - 1].copy()  # Eᵀ: each sample gathers its two mirror images
    for m in range(1, n):
        out[m] += d[n - 1 - m]
    for m in range(n - 1):
        out[m] += d[3 * n - 3 - m]
    return out


@dataclass(frozen=True)
class ZeroPhaseLowPass:
    """Forward–backward Butterworth low-pass.

    Parameters
    ----------
    cutoff_hz : float
        −3 dB frequency of one pass, Hz (0 < cutoff < Nyquist).
    order : int
        Butterworth order of one pass (1 … :data:`MAX_ORDER`).
    dt : float
        Sample time, s.
    key : str
        The config key it comes from, for error messages.
    """

    cutoff_hz: float
    order: int
    dt: float
    key: str = "learner.q_filter"
    _sos: np.ndarray = field(init=False, repr=False, compare=False)
    _zi: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        nyquist = 0.5 / self.dt
        if not 0 < self.cutoff_hz < nyquist:
            raise ConfigError(f"{self.key}.cutoff_hz must be in (0, {nyquist:g}) Hz, got {self.cutoff_hz}")
        if not 1 <= self.order <= MAX_ORDER:
            raise ConfigError(f"{self.key}.order must be in 1 … {MAX_ORDER}, got {self.order}")
        sos = butterworth_sos(self.order, self.cutoff_hz / nyquist)
        object.__setattr__(self, "_sos", sos)
        try:
            with np.errstate(divide="raise", invalid="raise"):
                object.__setattr__(self, "_zi", _initial_state(sos))
        except (np.linalg.LinAlgError, FloatingPointError):  # the poles sit on z = 1 to machine precision: no rest state exists
            raise ConfigError(f"{self.key}.cutoff_hz = {self.cutoff_hz:g} Hz is too low to design at dt = {self.dt:g} s "
                              f"(the filter's poles are at z = 1 to machine precision)") from None

    @property
    def poles(self) -> np.ndarray:
        """Poles of one pass in the z-plane (all inside the unit circle), section by section."""
        return np.concatenate([np.roots(section[3:]) for section in self._sos])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Filter along time (axis 0); ``x`` has shape (N, ...) with N ≥ 2."""
        x = np.asarray(x, dtype=float)
        return _sosfiltfilt(self._sos, self._zi, np.ascontiguousarray(x.reshape(x.shape[0], -1))).reshape(x.shape)

    def adjoint(self, y: np.ndarray) -> np.ndarray:
        """𝒬ᵀ y, the transpose of this filter as a linear map along time (axis 0), in O(N) (the edges make 𝒬
        non-symmetric); ``y`` has shape (N, ...) with N ≥ 2."""
        y = np.asarray(y, dtype=float)
        return _sosfiltfilt_adjoint(self._sos, self._zi, np.ascontiguousarray(y.reshape(y.shape[0], -1))).reshape(y.shape)

    def gain(self, omega: np.ndarray) -> np.ndarray:
        """|Q(e^{jωdt})| of the whole zero-phase filter, i.e. the one-pass magnitude squared.

        ``omega`` in rad/s.
        """
        z = np.exp(-1j * np.asarray(omega, dtype=float) * self.dt)[..., None]  # z⁻¹
        b, a = self._sos[:, :3], self._sos[:, 3:]
        h = np.prod((b[:, 0] + b[:, 1] * z + b[:, 2] * z * z) / (a[:, 0] + a[:, 1] * z + a[:, 2] * z * z), axis=-1)
        return np.abs(h) ** 2
