"""Random track irregularity samples, as ``trackdyn irregularity`` draws them."""

from __future__ import annotations

from typing import Any, Iterator, Sequence

import numpy as np

from . import _native

__all__ = ["Sample", "sample"]


class Sample:
    """A sample: ``x, z = sample(...)`` unpacks its positions and profile (m); the
    band parts, the PSD check and the warnings are attributes."""

    __slots__ = ("x", "z", "parts", "bands", "third_octaves", "warnings")

    def __init__(self, d: dict[str, Any]) -> None:
        #: Positions along the track (m).
        self.x: np.ndarray = d["x"]
        #: The profile (m, positive = dip).
        self.z: np.ndarray = d["z"]
        #: The same sample split by band (same random draws): label -> profile.
        self.parts: dict[str, np.ndarray] = d["parts"]
        #: Per band: target and sample standard deviation (mm).
        self.bands: list[dict[str, Any]] = d["bands"]
        #: The PSD check: per one-third octave, the Welch estimate against the target.
        self.third_octaves: list[dict[str, Any]] = d["third_octaves"]
        self.warnings: list[str] = d["warnings"]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter((self.x, self.z))

    def largest_psd_difference_db(self) -> float:
        """The largest |estimate - target| over the one-third octaves, in dB."""
        return max(abs(t["difference_db"]) for t in self.third_octaves)

    def __repr__(self) -> str:
        return f"Sample({len(self.z)} points, bands={list(self.parts)})"


def sample(
    spectra: Sequence[str] = ("german-low", "sato"),
    length_m: float = 200.0,
    dx_m: float = 0.00125,
    seed: int = 2014,
    method: str = "series",
    sato_a: float = 3.15e-7,
    taper_m: float = 0.0,
) -> Sample:
    """Draw a sample of the sum of ``spectra`` (items as ``--spectrum`` takes them:
    ``"german-low"``, ``"sato:0.01-1"``, ``"table=FILE:0.5-50"``) over ``length_m`` at
    ``dx_m``, with ``seed`` and ``method`` (``"series"`` or ``"ifft"``). The same
    defaults and the same numbers as ``trackdyn irregularity``."""
    return Sample(_native.irregularity_sample(list(spectra), length_m, dx_m, seed, method, sato_a, taper_m))
