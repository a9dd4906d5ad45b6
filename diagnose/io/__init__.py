"""Recordings in: the typed :class:`Recording` and the readers that produce it.

Layout of the package (each reader returns the same :class:`Recording`):

=====================  =====================================================
module                 owns
=====================  =====================================================
``recording``          :class:`Recording`, :class:`RecordingError`,
                       :class:`RecordingWarning`, ``fail`` (the one-line error)
``units``              unit spellings, ``name [unit]`` cells, g / m/s^2 / mV
                       conversion, :data:`STANDARD_GRAVITY`
``metadata``           ``key: value`` metadata; the sampling rate, sensitivity
                       and units it states
``checks``             format-independent checks of parsed arrays: gaps,
                       clipping, uniform time stamps, the choice of fs
``text_cells``         numbers, timestamps and nulls in text cells
``csv_layout``         sniffing a CSV: dialect, preamble, header, unit rows
``csv_columns``        the time, tach and data columns of a CSV
``csv_lines``          line ends, a truncated last line, file lines of rows
``csv_reader``         the CSV reader (the reference format)
``files``              regular files only; mapping / decompressing the bytes
``rates``              strict parsing of rates, intervals, sample counts
``dispatch``           :func:`read_recording`: the format from the first
                       bytes or the suffix, then its reader
=====================  =====================================================

A reader for another format (MATLAB ``.mat``, TDMS, WAV, HDF5, UFF58) is its
own module ``<format>_reader.py`` beside ``csv_reader``: it builds the arrays
from its file, names places in it for the shared ``checks``, reads its
key/value attributes with ``metadata`` and returns a :class:`Recording`.
The sampling rate is never guessed.
"""

from __future__ import annotations

from diagnose.io.dispatch import read_recording
from diagnose.io.recording import Recording, RecordingError, RecordingWarning
from diagnose.io.units import STANDARD_GRAVITY

__all__ = [
    "STANDARD_GRAVITY",
    "Recording",
    "RecordingError",
    "RecordingWarning",
    "read_recording",
]
