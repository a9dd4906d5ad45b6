"""Whether the stated tooth counts and speed fit the spectrum of a recording.

A nominal speed is refined on the strongest line within a few percent of the
stated mesh frequency (:mod:`diagnose.speed`); a refinement cannot tell
whether that line *is* the mesh. With the counts swapped (``--teeth 80 32``
for a 32-tooth pinion) the stated mesh lands between the true mesh harmonics
and the refinement locks onto whatever line is near. :func:`check_mesh_fit`
tests the stated kinematics against the spectrum: the strongest line above
half the stated mesh frequency of a gearbox is a mesh harmonic (or one of its
first sidebands), so it must lie within half a shaft order of a multiple of
the stated mesh frequency; if it does not, a
:class:`~diagnose.io.RecordingWarning` names it, with the pinion tooth count
the stated speed would imply.
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import NDArray

from diagnose.io import RecordingWarning
from diagnose.spectral import amplitude_spectrum

__all__ = ["check_mesh_fit"]


def check_mesh_fit(
    x: NDArray[np.float64],
    fs: float,
    *,
    mesh_hz: float,
    shaft_hz: float,
    z_pinion: int,
) -> bool:
    """Warn when the strongest line is no harmonic of the stated mesh frequency.

    Parameters
    ----------
    x : ndarray, shape (n_samples,)
        The vibration signal [unit].
    fs : float
        Sampling rate [Hz].
    mesh_hz, shaft_hz : float
        Stated (refined) mesh frequency and pinion rate [Hz].
    z_pinion : int
        Stated pinion tooth count.

    Returns
    -------
    bool
        True when the strongest line above ``mesh_hz / 2`` lies within
        ``shaft_hz / 2`` of a multiple of ``mesh_hz``; False (and a
        :class:`~diagnose.io.RecordingWarning`) otherwise.
    """
    freq, amp = amplitude_spectrum(x, fs)
    above = freq >= 0.5 * mesh_hz
    if not np.any(above):
        return True
    f_peak = float(freq[above][np.argmax(amp[above])])
    k = max(1, round(f_peak / mesh_hz))
    if abs(f_peak - k * mesh_hz) <= 0.5 * shaft_hz:
        return True
    warnings.warn(
        f"the stated teeth and speed do not fit the spectrum: its strongest line "
        f"above {0.5 * mesh_hz:.4g} Hz is at {f_peak:.6g} Hz (order "
        f"{f_peak / shaft_hz:.4g} of the stated pinion speed), no harmonic of the "
        f"stated mesh {mesh_hz:.6g} Hz ({z_pinion} teeth x {shaft_hz:.5g} Hz). "
        "Check --teeth (pinion first) and --rpm",
        RecordingWarning,
        stacklevel=3,
    )
    return False
