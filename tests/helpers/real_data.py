"""Where the tests find the real SpectraQuest recordings (one place for all of them).

The repository's ``data/spectraquest/`` holds excerpts of the six recordings
(the first :data:`EXCERPT_ROWS` rows of each, header kept; ``data/README.md``),
so a clone runs the real-data tests on its own. The full-length files are looked
for beside the repository, in ``../shared/data/spectraquest/``; only the checks
that need more than an excerpt (several detector segments per file, whole-file
baselines) read them, and only those skip when they are absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
EXCERPTS = REPO / "data" / "spectraquest"
FULL = REPO.parent / "shared" / "data" / "spectraquest"

LOADS = (0, 50, 90)
"""Loads of the recordings [%]."""
NAMES = tuple(f"{c}30hz{load}.csv.gz" for c in "hb" for load in LOADS)
EXCERPT_ROWS = 38_400
"""Samples per excerpt: 3.0 s at the inferred 12.8 kHz."""
FS = 12_800.0
"""Sampling rate [Hz], inferred from the spectrum (not documented by the source)."""
TEETH = (32, 80)
"""Pinion and gear teeth, inferred from the spectrum (not documented)."""


def _complete(directory: Path) -> bool:
    return all((directory / name).is_file() for name in NAMES)


def spectraquest_dir() -> Path | None:
    """The directory to read: the excerpts in data/ first, else the full files."""
    for directory in (EXCERPTS, FULL):
        if _complete(directory):
            return directory
    return None


def full_spectraquest_dir() -> Path | None:
    """The full-length recordings beside the repository, or None."""
    return FULL if _complete(FULL) else None


def is_excerpt(directory: Path) -> bool:
    """Whether ``directory`` holds the excerpts (not the full-length files)."""
    return directory.resolve() == EXCERPTS.resolve()


needs_spectraquest = pytest.mark.skipif(
    spectraquest_dir() is None,
    reason=f"SpectraQuest recordings found neither in {EXCERPTS} nor in {FULL}",
)
needs_full_spectraquest = pytest.mark.skipif(
    full_spectraquest_dir() is None,
    reason=f"needs the full-length SpectraQuest recordings (more than the "
    f"{EXCERPT_ROWS}-row excerpts in data/), not found at {FULL}",
)
