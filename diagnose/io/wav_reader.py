"""WAV recordings (``scipy.io.wavfile``): PCM 8/16/24/32-bit and float32/64.

What the file gives: the sampling rate (a header field, an unsigned integer;
0 means the file states none) and the channel count. What it does not give:
channel names (``ch0``, ``ch1``, ...) and units (``""``): a WAV holds
fractions of the recorder's full scale, not a physical quantity. Samples are
returned as that fraction, for every sample format alike: integer PCM is
divided by its full scale (int16 by 32768, 24- and 32-bit by 2**31 as scipy
returns 24-bit left-justified in int32, uint8 as (x - 128) / 128: all exact
in float64), float WAV is returned as written (+-1 full scale by convention).
Calibrate with ``units=`` and a known scale; text in INFO chunks is not
parsed for fs or units.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from diagnose.io.binary import Signal, assemble, library_errors
from diagnose.io.files import regular_file
from diagnose.io.recording import Recording, fail

__all__ = ["read_wav_recording"]

_FULL_SCALE = {
    np.dtype(np.int16): 32768.0,
    np.dtype(np.int32): 2.0**31,
    np.dtype(np.int64): 2.0**63,
}


def read_wav_recording(
    path: str | Path,
    *,
    fs: float | None = None,
    channels: str | int | Sequence[str | int] | None = None,
    tach: str | int | None = None,
    units: str | Sequence[str] | Mapping[str, str] | None = None,
) -> Recording:
    """Read a WAV file into a Recording (samples as fractions of full scale).

    Parameters and result as :func:`diagnose.io.read_recording`; ``fs`` from
    the header, refused when it is 0 unless the caller gives it.
    """
    from scipy.io import wavfile

    path = Path(path)
    regular_file(path)
    with library_errors(path, "WAV"), warnings.catch_warnings():
        warnings.simplefilter("ignore", wavfile.WavFileWarning)  # PEAK chunks &c.
        rate, raw = wavfile.read(path, mmap=False)
    if raw.ndim == 1:
        raw = raw[:, np.newaxis]
    if raw.ndim != 2 or raw.shape[1] == 0:
        fail(path, "", f"no samples (data of shape {raw.shape})")
    if raw.dtype == np.uint8:
        data = (raw.astype(np.float64) - 128.0) / 128.0
        kind = "PCM uint8"
    elif raw.dtype in _FULL_SCALE:
        data = raw.astype(np.float64) / _FULL_SCALE[raw.dtype]
        kind = f"PCM {raw.dtype.name}"
    elif raw.dtype.kind == "f":
        data = raw.astype(np.float64)
        kind = f"IEEE float{8 * raw.dtype.itemsize}"
    else:
        fail(path, "", f"unsupported WAV sample type {raw.dtype}")
    header_fs = float(rate) if int(rate) > 0 else None
    signals = [
        Signal(
            name=f"ch{k}",
            data=np.ascontiguousarray(data[:, k]),
            unit=None,
            fs=header_fs,
            fs_source=f"WAV header ({int(rate)} Hz)",
            place=f"channel {k}",
        )
        for k in range(data.shape[1])
    ]
    meta = {
        "wav_sample_format": kind,
        "wav_scaling": "fraction of full scale",
        "wav_header_rate_hz": str(int(rate)),
    }
    return assemble(
        path,
        signals,
        fs=fs,
        channels=channels,
        tach=tach,
        units=units,
        metadata=meta,
        no_fs="the WAV header states 0 Hz",
    )
