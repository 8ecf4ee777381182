"""trackdyn: vertical train – slab track – tunnel coupled dynamics, from Python.

The same library as the ``trackdyn`` command line, with nothing computed
differently: a run here gives the maxima of ``trackdyn run`` bit for bit.

>>> import trackdyn
>>> sc = trackdyn.Scenario.embedded("paper-case3").set("run.speed_km_h", 250)
>>> r = trackdyn.run(sc)                                     # doctest: +SKIP
>>> r.maxima["rail_displacement_mm"]                         # doctest: +SKIP

Invalid input raises :class:`ScenarioError` (a ``ValueError``) with the message the
command line prints; a run that fails numerically raises :class:`RunError`. While a
run or a study computes the GIL is released, and Ctrl-C raises ``KeyboardInterrupt``
within a fraction of a second.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from typing import Any, Iterator, Sequence

import numpy as np

from . import _native
from ._native import RunError, ScenarioError

__all__ = [
    "Scenario",
    "Result",
    "Table",
    "StudyResult",
    "ScenarioError",
    "RunError",
    "run",
    "receptance",
    "study",
    "fit",
    "design",
    "scenarios",
    "irregularity",
    "__version__",
]

__version__: str = _native.__version__

_MISSING = object()


class Scenario:
    """A scenario: a TOML document and its overrides, read and checked by the same
    code as ``trackdyn run`` (unknown keys are errors, every key has a default).

    Build one with :meth:`default`, :meth:`embedded`, :meth:`from_file` or
    :meth:`from_toml`; change it with :meth:`set`; read any value with
    ``sc["run.speed_km_h"]``.
    """

    __slots__ = ("_native",)

    def __init__(self, native: Any) -> None:
        self._native = native

    @classmethod
    def default(cls) -> "Scenario":
        """The reference scenario (paper case 3), as ``trackdyn run`` with no file."""
        return cls(_native.NativeScenario.embedded(_native.DEFAULT_SCENARIO))

    @classmethod
    def embedded(cls, name: str) -> "Scenario":
        """An embedded reference scenario by name (see :func:`scenarios`)."""
        return cls(_native.NativeScenario.embedded(name))

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> "Scenario":
        """A scenario file; files it names (profiles, spectra) resolve beside it."""
        return cls(_native.NativeScenario.from_file(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "<toml>") -> "Scenario":
        """A scenario from TOML text; ``name`` is how messages refer to it."""
        return cls(_native.NativeScenario.from_toml(text, name))

    def set(self, key: str, value: Any) -> "Scenario":
        """Override ``key`` (dotted, as ``--set``: ``"run.speed_km_h"``) and check the
        scenario again; returns the scenario, so calls chain. A wrong key or value
        raises :class:`ScenarioError` naming the override."""
        self._native.set(key, value)
        return self

    def copy(self) -> "Scenario":
        """An independent copy."""
        return Scenario(self._native.copy())

    def to_toml(self) -> str:
        """The whole scenario with every default filled in, as TOML."""
        return self._native.to_toml()

    def to_dict(self) -> dict[str, Any]:
        """The whole scenario with every default filled in, as nested dicts."""
        return self._native.to_dict()

    def check(self) -> list[str]:
        """Check what ``trackdyn run --check`` checks (including the files the scenario
        names); returns the warnings, raises :class:`ScenarioError` on an error."""
        return self._native.check()

    def __getitem__(self, key: str) -> Any:
        v = self.get(key, _MISSING)
        if v is _MISSING:
            raise KeyError(key)
        return v

    def get(self, key: str, default: Any = None) -> Any:
        """The value at a dotted key (``"track.mat.zones[0].stiffness_n_per_mm3"``)."""
        node: Any = self.to_dict()
        for part in key.split("."):
            name, _, rest = part.partition("[")
            if name:
                if not isinstance(node, dict) or name not in node:
                    return default
                node = node[name]
            while rest:
                idx, _, rest = rest.partition("]")
                rest = rest.lstrip("[")
                if not isinstance(node, list) or not idx.isdigit() or int(idx) >= len(node):
                    return default
                node = node[int(idx)]
        return node

    @property
    def name(self) -> str:
        """The scenario's ``name``."""
        return self._native.name

    @property
    def origin(self) -> str:
        """The file or embedded name it was read from."""
        return self._native.origin

    @property
    def overrides(self) -> list[str]:
        """The overrides applied, as ``key=value`` strings."""
        return self._native.overrides

    @property
    def steps(self) -> int:
        """The number of time steps of a run."""
        return self._native.steps

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, origin={self.origin!r}, overrides={self.overrides!r})"


class Table:
    """Named columns of one numpy array (``timeseries.csv`` or ``envelope.csv``)."""

    __slots__ = ("columns", "values")

    def __init__(self, columns: Sequence[str], flat: np.ndarray) -> None:
        self.columns: list[str] = list(columns)
        #: The values, one row a sample, one column a quantity.
        self.values: np.ndarray = np.asarray(flat).reshape(-1, len(self.columns))

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.values[:, self.columns.index(column)]
        except ValueError:
            raise KeyError(f"{column!r}: the columns are {', '.join(self.columns)}") from None

    def __len__(self) -> int:
        return self.values.shape[0]

    def to_pandas(self) -> "Any":
        """The table as a ``pandas.DataFrame`` (pandas must be installed)."""
        pd = _pandas()
        return pd.DataFrame(self.values, columns=self.columns)

    def __repr__(self) -> str:
        return f"Table({len(self)} rows, columns={self.columns!r})"


class Result:
    """The results of one run: what ``trackdyn run --out`` writes, in memory."""

    __slots__ = ("_native",)

    def __init__(self, native: Any) -> None:
        self._native = native

    @property
    def status(self) -> str:
        """``"complete"``: a run that did not finish raises instead."""
        return "complete"

    @property
    def maxima(self) -> dict[str, float]:
        """The 17 Table-5 maxima, units in the names (``rail_displacement_mm``)."""
        return self._native.maxima

    @property
    def static(self) -> dict[str, Any]:
        """The static state: wheel loads (kN) and rail displacement under each wheel."""
        return self._native.static_state

    @property
    def solver(self) -> dict[str, Any]:
        """Solver statistics: DOF, steps, contact iterations, wall time, threads."""
        return self._native.solver

    @property
    def contact_loss(self) -> dict[str, Any]:
        """Loss of wheel–rail contact: events, duration, worst wheel."""
        return self._native.contact_loss

    @property
    def warnings(self) -> list[str]:
        """The scenario's warnings, as the command line prints them."""
        return self._native.warnings

    @property
    def timeseries(self) -> Table | None:
        """The time histories (``timeseries.csv``), or None if the scenario writes none."""
        t = self._native.timeseries()
        return None if t is None else Table(*t)

    @property
    def envelope(self) -> Table:
        """The maxima along the track, node by node (``envelope.csv``)."""
        return Table(*self._native.envelope())

    @property
    def irregularity(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(x_m, z_m)`` of the irregularity profile used, or None (smooth track)."""
        return self._native.irregularity()

    @property
    def assessment(self) -> dict[str, Any] | None:
        """The vibration assessment of ``summary.json``: VAL, VLz (Wk), VLz (ISO
        2631:1985) and the peak level of rail, slab and tunnel at each observation
        point, dB re 1e-6 m/s² (docs/assessment.md); None if the scenario makes none."""
        return self._native.summary().get("assessment")

    @property
    def spectra(self) -> list[dict[str, Any]] | None:
        """The one-third-octave band levels (``spectra.csv``), one dict a point, beam
        and band: ``x_m``, ``quantity``, ``band_hz``, ``exact_centre_hz``, ``rms_db``,
        ``max_running_rms_db``; None if the scenario makes no assessment.
        ``pandas.DataFrame(result.spectra)`` makes a table of it."""
        text = self._native.spectra_csv()
        if text is None:
            return None
        rows = list(csv.DictReader(io.StringIO(text)))
        return [{k: (v if k == "quantity" else float(v)) for k, v in r.items()} for r in rows]

    @property
    def receivers(self) -> list[dict[str, Any]] | None:
        """The receivers in the ground (``[ground]``, docs/ground.md) as ``summary.json``
        holds them: per receiver its place, VLz (ISO 2631:1985, dB re 1e-6 m/s²), VdB
        (re 1 µin/s), the FTA-style estimate, the margins to the criteria and its band
        spectra; None without receivers."""
        g = self._native.summary().get("receivers")
        return None if g is None else g["receivers"]

    @property
    def foundation_from_ground(self) -> dict[str, Any] | None:
        """The tunnel's foundation taken from the ground model
        (``track.foundation.ground_config``, docs/ground.md): the ground file, the fitted
        spring and dashpot with their spread over the fit band, the cache file and
        whether the fit was solved or read back; None when the scenario's two keys give
        the foundation."""
        return self._native.summary().get("foundation_from_ground")

    @property
    def receiver_bands(self) -> "Any":
        """``receivers.csv`` as a ``pandas.DataFrame``: one row a receiver and band, the
        velocity (dB re 1e-9 m/s and VdB), acceleration (dB re 1e-6 m/s²), and the
        coherent and FTA-style velocity over the record; None without receivers
        (pandas must be installed)."""
        rs = self.receivers
        if rs is None:
            return None
        rows = []
        for r in rs:
            for i, band in enumerate(r["bands_hz"]):
                rows.append({
                    "receiver": r["name"], "across_m": r["across_m"], "along_m": r["along_m"],
                    "depth_m": r["depth_m"], "band_hz": band,
                    "velocity_db": r["velocity_db"][i], "velocity_vdb": r["velocity_vdb"][i],
                    "acceleration_db": r["acceleration_db"][i],
                    "coherent_record_db": r["coherent_record_db"][i],
                    "fta_record_db": r["fta"][i]["velocity_db"],
                })
        return _pandas().DataFrame(rows)

    def summary(self) -> dict[str, Any]:
        """The whole ``summary.json`` as a dict."""
        return self._native.summary()

    def write(self, dir: str | os.PathLike[str], force: bool = False) -> list[str]:
        """Write exactly what ``trackdyn run --out DIR`` writes; returns the files. An
        existing result directory is not overwritten unless ``force``."""
        return self._native.write(os.fspath(dir), force)

    def __repr__(self) -> str:
        s = self.solver
        return f"Result(complete, {s.get('dof')} DOF, {s.get('steps')} steps)"


def _scenario(s: "Scenario | str | os.PathLike[str]") -> Scenario:
    if isinstance(s, Scenario):
        return s
    text = os.fspath(s)
    if os.path.exists(text):
        return Scenario.from_file(text)
    return Scenario.embedded(text)


def run(
    scenario: "Scenario | str | os.PathLike[str]" = None,  # type: ignore[assignment]
    threads: "str | int" = "auto",
    progress: bool = True,
) -> Result:
    """Run a scenario (a :class:`Scenario`, an embedded name or a file; by default the
    reference scenario). ``threads`` is ``"auto"``, 1 or 2, as ``--threads``; the numbers
    do not depend on it. A progress bar shows on a terminal unless ``progress=False``."""
    sc = Scenario.default() if scenario is None else _scenario(scenario)
    return Result(_native.run_scenario(sc._native, threads, progress))


def receptance(
    scenario: "Scenario | str | os.PathLike[str]" = None,  # type: ignore[assignment]
    at_m: float | None = None,
    band_hz: tuple[float, float] = (1.0, 5000.0),
    per_decade: int = 200,
) -> dict[str, Any]:
    """The track's receptances, as ``trackdyn receptance`` computes them (the same
    numbers): for a unit harmonic force on the rail above the fastener nearest ``at_m``
    (default: the first observation point) and at the mid-span after it, on a
    logarithmic grid of ``per_decade`` frequencies a decade over ``band_hz``.

    Returns a dict: ``frequency_hz`` (array); ``fastener`` and ``mid_span`` (on smeared
    fasteners ``load1``, ``load2``), each with ``x_m`` and the complex receptances
    ``rail``, ``slab`` and ``tunnel`` (arrays, m/N, displacement over force, both
    positive downward); ``estimates`` (hand estimates of the resonances, Hz) and
    ``resonances`` (the peaks found, each named after the nearest estimate)."""
    sc = Scenario.default() if scenario is None else _scenario(scenario)
    lo, hi = band_hz
    return _native.receptance(sc._native, at_m, (float(lo), float(hi)), int(per_decade))


def _toml_value(v: Any) -> str:
    """A Python value as a TOML value, for a ``key=value`` override."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    raise TypeError(f"override value {v!r}: a bool, number or string")


def calibrate_foundation(
    scenario: "Scenario | str | os.PathLike[str]" = None,  # type: ignore[assignment]
    config: "str | os.PathLike[str] | None" = None,
    overrides: "dict[str, Any] | None" = None,
) -> dict[str, Any]:
    """The tunnel's Winkler foundation stiffness from the static 3D slab track–tunnel–soil
    model, as ``trackdyn calibrate-foundation`` finds it (the same numbers, no files).

    ``config`` is a 3D model file (TOML; default: the paper's tunnel, see
    docs/foundation-3d.md); ``overrides`` sets its keys, e.g.
    ``{"soil.poisson_ratio": 0.3}``. Returns a dict: ``report`` (what calibration.json
    holds: ``stiffness_n_per_m2`` for the half model, ``stiffness_whole_section_mpa``,
    ``scenario_line``, both settlements, the mesh, the wall times, the soil's damping
    estimate) and ``profile_3d``, ``profile_2d`` (``z_m`` from the train's centre and
    ``settlement_mm``, arrays)."""
    sc = Scenario.default() if scenario is None else _scenario(scenario)
    text = None
    origin = "paper tunnel (default)"
    if config is not None:
        path = os.fspath(config)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        origin = path
    sets = [f"{k}={_toml_value(v)}" for k, v in (overrides or {}).items()]
    return _native.calibrate_foundation(sc._native, text, origin, sets)


class StudyResult:
    """A study's results: Table 5 (:attr:`table`), the design rule and every run."""

    def __init__(self, doc: dict[str, Any], out: str | None) -> None:
        self._doc = doc
        #: Where the study wrote its files (None: a temporary directory, now removed).
        self.out = out

    @property
    def status(self) -> str:
        return self._doc["status"]

    @property
    def cases(self) -> list[dict[str, Any]]:
        """Per case: name, scenario, seeds, mat stiffness and each quantity's statistics."""
        return self._doc["cases"]

    @property
    def runs(self) -> list[dict[str, Any]]:
        return self._doc["runs"]

    @property
    def design_rule(self) -> dict[str, Any] | None:
        """The design rule (lowest mat stiffness meeting the rail displacement limit)."""
        return self._doc["design_rule"]

    @property
    def insertion_loss(self) -> list[dict[str, Any]] | None:
        """Per case the insertion loss against the reference (``insertion_loss.csv``):
        ``case``, ``note`` (why there is none, for unlike irregularities) and ``rows``,
        each with ``x_m``, ``quantity`` (a beam, or "ground <receiver>"), ``measure``
        ("band", "val_db", "vlz_wk_db", "vlz_iso2631_1985_db", "vdb"), ``band_hz``, ``loss_db`` (n, mean, sd, min, max or
        None) and ``predicted_db`` (from the transfer receptances, tunnel bands)."""
        return self._doc.get("insertion_loss")

    @property
    def insertion_loss_table(self) -> "Any":
        """Every insertion loss as a ``pandas.DataFrame``: one row a case, point (``x_m``),
        quantity (a beam, or ``"ground <receiver>"`` for a receiver in the ground),
        measure and band, with n, mean, sd, min and max over the seed pairs and the
        predicted loss; None without an assessment (pandas must be installed)."""
        il = self.insertion_loss
        if il is None:
            return None
        rows = []
        for c in il:
            for r in c["rows"]:
                st = r.get("loss_db") or {}
                rows.append({
                    "case": c["case"], "x_m": r["x_m"], "quantity": r["quantity"],
                    "measure": r["measure"], "band_hz": r["band_hz"],
                    **{k: st.get(k) for k in ("n", "mean", "sd", "min", "max")},
                    "predicted_db": r.get("predicted_db"), "note": c.get("note"),
                })
        return _pandas().DataFrame(rows)

    @property
    def design_rule_sentence(self) -> str | None:
        """The design rule in the words of table5.md."""
        return self._doc["design_rule_sentence"]

    @property
    def wall_time_s(self) -> float:
        return self._doc["wall_time_s"]

    def records(self) -> list[dict[str, Any]]:
        """Table 5 as rows: case, quantity, label, unit, n, mean, sd, min, max."""
        rows = []
        labels = {k: (label, unit) for k, label, unit in self._doc["quantities"]}
        for c in self.cases:
            for key, st in c["quantities"].items():
                label, unit = labels.get(key, (key, ""))
                rows.append({"case": c["name"], "quantity": key, "label": label, "unit": unit, **st})
        return rows

    @property
    def table(self) -> "Any":
        """Table 5 as a ``pandas.DataFrame``: one row a case and quantity, with the
        mean, sd, min and max over the seeds (pandas must be installed)."""
        pd = _pandas()
        return pd.DataFrame(self.records()).set_index(["case", "quantity"])

    def __repr__(self) -> str:
        return f"StudyResult({self._doc['study']!r}, {self.status}, {len(self.cases)} cases)"


def study(
    study: "str | os.PathLike[str]" = "paper",
    seeds: int | None = None,
    jobs: int | None = None,
    out: "str | os.PathLike[str] | None" = None,
    plots: bool | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> StudyResult:
    """Run a study as ``trackdyn study`` does: ``"paper"`` (the embedded paper study) or
    a study file; ``seeds`` per random case and ``jobs`` in parallel as the options of
    the same names. With ``out`` the files (table5.md, study.json, runs, plots) are
    written there; without, into a temporary directory that is removed afterwards (and
    no plots are drawn unless ``plots=True``)."""
    spec = None if os.fspath(study) == "paper" else os.fspath(study)
    if out is None:
        with tempfile.TemporaryDirectory(prefix="trackdyn-study-") as tmp:
            doc = _native.run_study(spec, seeds, jobs, os.path.join(tmp, "study"),
                                    bool(plots), resume, force, progress)
        return StudyResult(doc, None)
    doc = _native.run_study(spec, seeds, jobs, os.fspath(out),
                            True if plots is None else plots, resume, force, progress)
    return StudyResult(doc, os.fspath(out))


def _search(kind: str, file: "str | os.PathLike[str]", out: "str | os.PathLike[str] | None",
            jobs: int | None, plots: bool | None, resume: bool, force: bool,
            progress: bool) -> dict[str, Any]:
    if out is None:
        with tempfile.TemporaryDirectory(prefix=f"trackdyn-{kind}-") as tmp:
            return _native.run_search(kind, os.fspath(file), os.path.join(tmp, kind), jobs,
                                      bool(plots), resume, force, progress)
    return _native.run_search(kind, os.fspath(file), os.fspath(out), jobs,
                              True if plots is None else plots, resume, force, progress)


def fit(
    file: "str | os.PathLike[str]",
    out: "str | os.PathLike[str] | None" = None,
    jobs: int | None = None,
    plots: bool | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Run a fit file as ``trackdyn fit FILE --out OUT`` does and return its fit.json as a
    dict: ``parameters`` (each ``optimum``, ``standard_error`` and ``interval_1sd``,
    ``at_bound``), ``correlations``, ``undetermined``, ``objective``, ``targets`` (model
    and residual at the start, the optimum and the own time step), ``history``. Without
    ``out`` the evaluations go to a temporary directory that is removed afterwards."""
    return _search("fit", file, out, jobs, plots, resume, force, progress)


def design(
    file: "str | os.PathLike[str]",
    out: "str | os.PathLike[str] | None" = None,
    jobs: int | None = None,
    plots: bool | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = True,
) -> dict[str, Any]:
    """Answer a design file as ``trackdyn design FILE --out OUT`` does and return its
    design.json as a dict: ``value`` (the end of the final bracket that meets the limit),
    ``failing_value``, ``bracket_width``, ``points`` (every evaluated value, its seeds and
    statistic) and ``sentence``."""
    return _search("design", file, out, jobs, plots, resume, force, progress)


def scenarios() -> list[tuple[str, str]]:
    """The embedded reference scenarios: ``(name, summary)``."""
    return _native.scenarios()


def _pandas() -> Any:
    try:
        import pandas as pd  # noqa: PLC0415
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("this needs pandas: pip install pandas") from e
    return pd


from . import irregularity  # noqa: E402  (the submodule uses the names above)
