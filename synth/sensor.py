"""Sensor model: from the simulated bearing motion to what an accelerometer records.

The dynamics return the accelerations of the pinion and gear centres at the
integrator's rate. A recorded signal differs from them in four ways, applied
here in this order (:func:`measure`):

1. **Transfer path.** Housing and mount between bearing and accelerometer
   form a structural resonance: a base-excited single-degree-of-freedom
   transmissibility (:func:`transfer_path_sos`), applied at the integrator
   rate so that no content above the output Nyquist frequency is folded.
   It is causal, like the structure it models: its phase lag is physics.
2. **Anti-aliasing and sampling.** A **zero-phase** elliptic low-pass,
   flat within 0.1 dB to 0.4 fs and at least 80 dB down from fs/2
   (:func:`anti_alias_sos` applied forward and backward by
   :func:`anti_alias`), then sampling at the output rate (every k-th sample
   for an integer rate ratio, linear interpolation otherwise). Being
   zero-phase, it adds no delay: the accelerometers stay aligned with the
   tach, which matters for synchronous averaging and angle-domain work (a
   causal order-10 elliptic filter would delay 300-2000 Hz by about
   0.23 ms, some 4 degrees of pinion at 3000 rpm). A real DAQ's
   linear-phase decimator has a constant delay that its driver removes;
   this is that, without the residual. It needs a settling margin at both
   ends of the record (:class:`SensorModel`).
3. **Noise.** White Gaussian noise per channel at a signal-to-noise ratio
   relative to that channel's own noise-free power (:func:`add_noise`).
4. **Tach.** A once-per-revolution 0-5 V pulse whose rising edge crosses
   2.5 V at pinion angle 0 (mod 2 pi), the angle where pinion tooth 0
   enters mesh (docs/conventions.md), stored as a channel (:func:`tach_signal`).

Channels (:data:`CHANNELS`): accelerometers on the pinion and gear bearing
housings along x (perpendicular to the line of centres, the paper's
vertical) and y (along the line of centres, the paper's horizontal; ``y_p``
is the horizontal accelerometer of the paper's Fig. 17), then the tach.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from synth import _kernels as _k

__all__ = [
    "ACCELEROMETERS",
    "CHANNELS",
    "FILTERS",
    "STANDARD_GRAVITY",
    "UNITS",
    "Channel",
    "SensorModel",
    "add_noise",
    "anti_alias",
    "anti_alias_sos",
    "check_unit",
    "measure",
    "sample",
    "tach_signal",
    "transfer_path_sos",
]

STANDARD_GRAVITY = 9.80665
"""Standard gravity, for signals stored in g [m/s^2]."""

UNITS = ("m/s^2", "g")
"""Units the accelerometer channels can be stored in (the only definition)."""

FILTERS = {
    "transfer_path": "causal base-excited SDOF resonance at the integrator rate "
    "(physical phase lag kept)",
    "anti_alias": "zero-phase elliptic low-pass (forward-backward, "
    "scipy.signal.sosfiltfilt): flat within 0.1 dB to 0.4 fs, >= 80 dB down from "
    "fs/2, no delay between accelerometers and tach",
}
"""What the sensor model does to the accelerometer signals (for the manifest)."""


def check_unit(unit: str) -> None:
    """Raise a one-line ``ValueError`` unless ``unit`` is one of :data:`UNITS`."""
    if unit not in UNITS:
        raise ValueError(
            f"unit must be one of {', '.join(repr(u) for u in UNITS)}, got {unit!r}"
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Channel:
    """One stored channel.

    Parameters
    ----------
    name : str
        Column name in ``signals`` and the labels.
    unit : str
        Unit of the stored values ("m/s^2", "g" or "V").
    source : str
        The simulated quantity it measures (a ``Response`` attribute).
    orientation : str
        Where the sensor sits and which way it points.
    """

    name: str
    unit: str
    source: str
    orientation: str


_X = "x: perpendicular to the line of centres (the paper's vertical)"
_Y = "y: along the line of centres (the paper's horizontal)"
ACCELEROMETERS: tuple[Channel, ...] = (
    Channel(
        name="acc_pinion_x",
        unit="m/s^2",
        source="ax_p",
        orientation=f"pinion bearing housing, {_X}",
    ),
    Channel(
        name="acc_pinion_y",
        unit="m/s^2",
        source="ay_p",
        orientation=f"pinion bearing housing, {_Y}",
    ),
    Channel(
        name="acc_gear_x",
        unit="m/s^2",
        source="ax_g",
        orientation=f"gear bearing housing, {_X}",
    ),
    Channel(
        name="acc_gear_y",
        unit="m/s^2",
        source="ay_g",
        orientation=f"gear bearing housing, {_Y}",
    ),
)
"""The accelerometer channels, in stored order (unit before any conversion to g)."""

TACH = Channel(
    name="tach",
    unit="V",
    source="theta_p",
    orientation="once per pinion revolution; rising edge through 2.5 V at pinion "
    "angle 0 (tooth 0 enters mesh)",
)

CHANNELS: tuple[Channel, ...] = (*ACCELEROMETERS, TACH)
"""All stored channels in ``signals`` order, accelerations in m/s^2."""


def channels_for(unit: str) -> tuple[Channel, ...]:
    """Return :data:`CHANNELS` with the accelerometers in ``unit`` (:data:`UNITS`)."""
    check_unit(unit)
    return (*(replace(c, unit=unit) for c in ACCELEROMETERS), TACH)


def transfer_path_sos(
    resonance_frequency: float, damping_ratio: float, fs: float
) -> NDArray[np.float64]:
    r"""Digital transmissibility of one structural resonance (base excitation).

    Parameters
    ----------
    resonance_frequency : float
        Natural frequency :math:`f_n` of the housing/mount [Hz]; below
        ``0.45 * fs``.
    damping_ratio : float
        Damping ratio :math:`\zeta`, in (0, 1) [-].
    fs : float
        Rate of the signal it filters (the integrator rate) [Hz].

    Returns
    -------
    sos : ndarray, shape (1, 6)
        Second-order section for :func:`scipy.signal.sosfilt`.

    Notes
    -----
    Absolute acceleration of a mass on a spring-damper whose base moves
    with the bearing:

    .. math::
        H(s) = \frac{2\zeta\omega_n s + \omega_n^2}{s^2 + 2\zeta\omega_n s
        + \omega_n^2},\qquad \omega_n = 2\pi f_n,

    unit gain at low frequency, a peak of about :math:`1/(2\zeta)` at
    :math:`f_n`, roll-off of 20 dB/decade above. Discretised by the bilinear
    transform pre-warped at :math:`f_n`, so the peak stays at :math:`f_n`.

    Examples
    --------
    >>> sos = transfer_path_sos(3000.0, 0.05, 200_000.0)
    >>> _, h = signal.sosfreqz(sos, worN=[0.0, 3000.0], fs=200_000.0)
    >>> np.round(np.abs(h), 2)
    array([ 1.  , 10.05])
    """
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs must be > 0, got {fs!r}")
    if not (0 < resonance_frequency < 0.45 * fs):
        raise ValueError(
            f"resonance_frequency must be in (0, 0.45 fs) = (0, {0.45 * fs:.6g}) Hz, "
            f"got {resonance_frequency!r}"
        )
    if not (0 < damping_ratio < 1):
        raise ValueError(f"damping_ratio must be in (0, 1), got {damping_ratio!r}")
    wn = 2 * fs * math.tan(math.pi * resonance_frequency / fs)  # pre-warped [rad/s]
    b = [2 * damping_ratio * wn, wn**2]
    a = [1.0, 2 * damping_ratio * wn, wn**2]
    bz, az = signal.bilinear(b, a, fs=fs)
    return signal.tf2sos(bz, az)


def anti_alias_sos(
    fs_in: float,
    fs_out: float,
    *,
    passband: float = 0.4,
    stopband: float = 0.5,
    ripple_db: float = 0.1,
    attenuation_db: float = 80.0,
) -> NDArray[np.float64]:
    """Elliptic anti-aliasing low-pass before sampling at ``fs_out``, one pass.

    :func:`anti_alias` applies it forward and backward (zero phase); the
    specification below is that of the applied, two-pass response.

    Parameters
    ----------
    fs_in : float
        Rate of the filtered signal [Hz].
    fs_out : float
        Output sampling rate [Hz], <= ``fs_in``.
    passband : float, default 0.4
        Passband edge as a fraction of ``fs_out`` [-].
    stopband : float, default 0.5
        Stopband edge as a fraction of ``fs_out`` [-] (0.5: Nyquist).
    ripple_db : float, default 0.1
        Largest passband ripple of the two-pass response [dB]; each pass
        gets half.
    attenuation_db : float, default 80.0
        Smallest stopband attenuation of the two-pass response [dB]; each
        pass gets half.

    Returns
    -------
    sos : ndarray, shape (n_sections, 6)

    Notes
    -----
    Like the digital filter of a sigma-delta DAQ: flat within 0.1 dB to
    0.4 fs_out and at least 80 dB down from the output Nyquist frequency on,
    so nothing folds back into the band (order from
    :func:`scipy.signal.ellipord` for half the ripple and attenuation per
    pass, made odd for unit gain at 0 Hz: 7 at fs_in = 90 kHz, fs_out = 10 kHz).
    """
    if not (0 < fs_out <= fs_in):
        raise ValueError(
            f"fs_out must be in (0, fs_in = {fs_in:.6g}] Hz, got {fs_out!r}"
        )
    if not (0 < passband < stopband <= 0.5):
        raise ValueError(
            f"need 0 < passband < stopband <= 0.5 (fractions of fs_out), got "
            f"{passband!r}, {stopband!r}"
        )
    wp, ws = passband * fs_out, stopband * fs_out
    # per pass half of each figure: forward-backward squares the magnitude
    rp, rs = 0.5 * ripple_db, 0.5 * attenuation_db
    order, wn = signal.ellipord(wp, ws, rp, rs, fs=fs_in)
    order += 1 - order % 2  # odd: unit gain at 0 Hz (the ripple dips below it)
    return signal.ellip(order, rp, rs, wn, btype="low", output="sos", fs=fs_in)


@functools.lru_cache(maxsize=16)
def _anti_alias_design(
    fs_in: float, fs_out: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]:
    """:func:`anti_alias_sos`, its ``sosfilt_zi`` and ``sosfiltfilt``'s edge (cached).

    The arrays are read-only (shared by the runs of a process).
    """
    sos = anti_alias_sos(fs_in, fs_out)
    zi = signal.sosfilt_zi(sos)
    n_taps = 2 * sos.shape[0] + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())
    for a in (sos, zi):
        a.setflags(write=False)
    return sos, zi, 3 * int(n_taps)


def anti_alias(x: ArrayLike, fs_in: float, fs_out: float) -> NDArray[np.float64]:
    """Zero-phase anti-aliasing of ``x`` (..., n) before sampling at ``fs_out``.

    Parameters
    ----------
    x : array_like, shape (..., n)
        Signal at ``fs_in`` [any unit].
    fs_in, fs_out : float
        Its rate and the output rate [Hz].

    Returns
    -------
    ndarray, shape (..., n)
        ``x`` through :func:`anti_alias_sos` forward and backward
        (:func:`scipy.signal.sosfiltfilt`): no delay at any frequency,
        magnitude squared. The ends see start-up transients; keep a margin
        of settled samples at both ends.
    """
    return signal.sosfiltfilt(anti_alias_sos(fs_in, fs_out), x, axis=-1)


def sample(
    x: NDArray[np.float64], fs_in: float, fs_out: float, n_out: int, *, start: int = 0
) -> NDArray[np.float64]:
    """Sample ``x`` (..., n_in) taken at ``fs_in`` at the output rate.

    Parameters
    ----------
    x : ndarray, shape (..., n_in)
        Band-limited signal at ``fs_in`` [any unit].
    fs_in, fs_out : float
        Input and output rates [Hz].
    n_out : int
        Samples to return [-].
    start : int, default 0
        Input sample where output sample 0 lies [-].

    Returns
    -------
    ndarray, shape (..., n_out)
        ``x[..., start::k]`` when ``k = fs_in / fs_out`` is an integer, else
        linear interpolation at ``start + n fs_in / fs_out``.
    """
    ratio = fs_in / fs_out
    k = round(ratio)
    if abs(ratio - k) < 1e-9 * ratio:
        out = x[..., start : start + k * n_out : k]
    else:
        pos = start + np.arange(n_out) * ratio
        idx = np.arange(x.shape[-1])
        out = np.stack([np.interp(pos, idx, row) for row in x.reshape(-1, x.shape[-1])])
        out = out.reshape(*x.shape[:-1], n_out)
    if out.shape[-1] != n_out:
        raise ValueError(
            f"the input holds {x.shape[-1]} samples at {fs_in:.6g} Hz, too few for "
            f"{n_out} output samples at {fs_out:.6g} Hz from sample {start}"
        )
    return out


def add_noise(
    x: NDArray[np.float64], snr_db: float, rng: np.random.Generator
) -> NDArray[np.float64]:
    r"""Add white Gaussian noise at a signal-to-noise ratio, per channel.

    Parameters
    ----------
    x : ndarray, shape (n_channels, n_samples)
        Noise-free signals [any unit].
    snr_db : float
        :math:`10\log_{10}(P_x/P_n)` [dB], where :math:`P_x` is the mean
        square of each channel; ``inf`` adds nothing.
    rng : numpy.random.Generator
        Source of the noise.

    Returns
    -------
    ndarray, shape (n_channels, n_samples)
        ``x`` plus noise of standard deviation
        :math:`\sqrt{P_x 10^{-\mathrm{SNR}/10}}` per channel.
    """
    x = np.asarray(x, dtype=np.float64)
    if math.isnan(snr_db):
        raise ValueError("snr_db must be a number, got nan")
    if snr_db == math.inf:
        return x.copy()
    power = np.mean(x**2, axis=-1, keepdims=True)
    sigma = np.sqrt(power * 10.0 ** (-snr_db / 10.0))
    return x + sigma * rng.standard_normal(x.shape)


def tach_signal(
    theta: ArrayLike,
    *,
    amplitude: float = 5.0,
    duty: float = 0.05,
    edge_samples: float = 2.0,
) -> NDArray[np.float64]:
    r"""Once-per-revolution tach pulse train from the sampled pinion angle.

    Parameters
    ----------
    theta : array_like, shape (n_samples,)
        Total pinion angle at the output samples [rad], increasing.
    amplitude : float, default 5.0
        High level [V].
    duty : float, default 0.05
        Fraction of a revolution the pulse stays high [-].
    edge_samples : float, default 2.0
        Rise and fall time in output samples [-]; a finite edge lets a
        reader place the crossing between samples.

    Returns
    -------
    ndarray, shape (n_samples,)
        0 V low, ``amplitude`` high; rises through ``amplitude/2`` exactly
        at :math:`\theta \equiv 0 \pmod{2\pi}` (linearly interpolated
        between samples), falls at :math:`2\pi\,\mathrm{duty}`.
    """
    theta = np.asarray(theta, dtype=np.float64)
    if not 0 < duty < 0.5:
        raise ValueError(f"duty must be in (0, 0.5), got {duty!r}")
    step = np.abs(np.gradient(theta)) if theta.size > 1 else np.ones_like(theta)
    width = np.minimum(edge_samples * step, math.pi * duty)  # edge width [rad]
    phase = np.mod(theta, 2 * math.pi)
    signed = np.where(phase < math.pi, phase, phase - 2 * math.pi)  # distance from 0
    rise = np.clip(0.5 + signed / width, 0.0, 1.0)
    fall = np.clip(0.5 + (2 * math.pi * duty - signed) / width, 0.0, 1.0)
    return amplitude * np.minimum(rise, fall)


def measure(
    acceleration: ArrayLike,
    theta_p: ArrayLike,
    *,
    fs_in: float,
    fs: float,
    n_samples: int,
    resonance_frequency: float,
    resonance_damping: float,
    snr_db: float,
    rng: np.random.Generator,
    unit: str = "m/s^2",
    skip: int = 0,
) -> NDArray[np.float32]:
    """Turn simulated bearing accelerations and the pinion angle into recordings.

    Parameters
    ----------
    acceleration : array_like, shape (4, n_in)
        Accelerations ``ax_p, ay_p, ax_g, ay_g`` at the integrator rate
        [m/s^2] (the order of :data:`ACCELEROMETERS`).
    theta_p : array_like, shape (n_in,)
        Total pinion angle at the same instants [rad].
    fs_in : float
        Integrator (input) rate [Hz].
    fs : float
        Output sampling rate [Hz].
    n_samples : int
        Output samples per channel [-].
    resonance_frequency, resonance_damping : float
        Transfer-path resonance [Hz] and damping ratio [-]
        (:func:`transfer_path_sos`).
    snr_db : float
        Noise level of every accelerometer channel [dB] (:func:`add_noise`).
    rng : numpy.random.Generator
        Source of the noise.
    unit : {"m/s^2", "g"}, default "m/s^2"
        Unit of the stored accelerations (:data:`UNITS`).
    skip : int, default 0
        Input samples to drop first, so that the filters' start-up
        transients stay out of the record [-]. The input should also run
        on for a margin after the record: the zero-phase anti-alias filter
        sees the end of the input too.

    Returns
    -------
    ndarray of float32, shape (5, n_samples)
        Channels in :data:`CHANNELS` order; the tach in V.

    Examples
    --------
    >>> fs_in, fs = 80_000.0, 10_000.0
    >>> t = np.arange(9_600) / fs_in
    >>> acc = np.tile(np.sin(2 * np.pi * 270 * t), (4, 1))
    >>> out = measure(acc, 2 * np.pi * 10 * t, fs_in=fs_in, fs=fs, n_samples=1000,
    ...               resonance_frequency=3e3, resonance_damping=0.05, snr_db=np.inf,
    ...               rng=np.random.default_rng(0), skip=800)
    >>> out.shape, out.dtype, round(float(out[0].std() * np.sqrt(2)), 2)
    ((5, 1000), dtype('float32'), 1.01)
    """
    check_unit(unit)
    acc = np.asarray(acceleration, dtype=np.float64)
    theta = np.asarray(theta_p, dtype=np.float64)
    if acc.ndim != 2 or acc.shape[0] != len(ACCELEROMETERS):
        raise ValueError(f"acceleration must have shape (4, n), got {acc.shape}")
    if theta.shape != acc.shape[-1:]:
        raise ValueError(
            f"theta_p must have shape ({acc.shape[-1]},), got {theta.shape}"
        )
    path = transfer_path_sos(resonance_frequency, resonance_damping, fs_in)
    # the causal transfer path (physics), then the zero-phase anti-alias: the
    # values of signal.sosfilt and anti_alias, in one compiled pass
    aa, aa_zi, edge = _anti_alias_design(fs_in, fs)
    if acc.shape[-1] <= edge:
        raise ValueError(
            f"the input holds {acc.shape[-1]} samples, too few for the "
            f"anti-alias filter's {edge}-sample edges"
        )
    ext = _k.sensor_filter(np.ascontiguousarray(acc), path, aa, aa_zi, edge)
    out = sample(ext[:, edge : edge + acc.shape[-1]], fs_in, fs, n_samples, start=skip)
    if unit == "g":
        out = out / STANDARD_GRAVITY
    out = add_noise(out, snr_db, rng)
    tach = tach_signal(sample(theta[np.newaxis], fs_in, fs, n_samples, start=skip)[0])
    return np.vstack([out, tach]).astype(np.float32)


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorModel:
    """Configuration of :func:`measure` for one run (SI units).

    Parameters
    ----------
    fs : float
        Output sampling rate [Hz].
    resonance_frequency : float, default 3000.0
        Transfer-path resonance [Hz].
    resonance_damping : float, default 0.05
        Its damping ratio [-].
    snr_db : float, default inf
        Accelerometer signal-to-noise ratio [dB].
    unit : {"m/s^2", "g"}, default "m/s^2"
        Unit of the stored accelerations.
    settle_time : float, default 0.02
        Extra simulated time before the record, and again after it, dropped
        after filtering so that filter transients do not enter it (the
        zero-phase anti-alias filter runs backward from the end too) [s].
    """

    fs: float
    resonance_frequency: float = 3_000.0
    resonance_damping: float = 0.05
    snr_db: float = math.inf
    unit: str = "m/s^2"
    settle_time: float = 0.02

    def __post_init__(self) -> None:
        if not (math.isfinite(self.fs) and self.fs > 0):
            raise ValueError(f"fs must be > 0, got {self.fs!r}")
        check_unit(self.unit)
        if not (0 < self.resonance_damping < 1):
            raise ValueError(
                f"resonance_damping must be in (0, 1), got {self.resonance_damping!r}"
            )
        if self.settle_time < 0:
            raise ValueError(f"settle_time must be >= 0, got {self.settle_time!r}")

    @property
    def channels(self) -> tuple[Channel, ...]:
        """The stored channels in order, with their units."""
        return channels_for(self.unit)

    @property
    def settle_samples(self) -> int:
        """Output samples of :attr:`settle_time`, rounded up [-]."""
        return math.ceil(self.settle_time * self.fs - 1e-9)

    def total_samples(self, n_samples: int) -> int:
        """Output samples to simulate for a record of ``n_samples``: both margins."""
        return 2 * self.settle_samples + n_samples

    def measure(
        self,
        acceleration: ArrayLike,
        theta_p: ArrayLike,
        *,
        fs_in: float,
        n_samples: int,
        rng: np.random.Generator,
    ) -> NDArray[np.float32]:
        """Apply :func:`measure`, dropping the first :attr:`settle_samples` outputs.

        ``acceleration`` and ``theta_p`` must cover ``settle_samples +
        n_samples`` output samples, and should cover :attr:`total_samples`
        (a settling margin after the record too).
        """
        skip = round(self.settle_samples * fs_in / self.fs)
        return measure(
            acceleration,
            theta_p,
            fs_in=fs_in,
            fs=self.fs,
            n_samples=n_samples,
            resonance_frequency=self.resonance_frequency,
            resonance_damping=self.resonance_damping,
            snr_db=self.snr_db,
            rng=rng,
            unit=self.unit,
            skip=skip,
        )
