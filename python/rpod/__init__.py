"""rpod from Python: launch sweeps, fly one run and query datasets, with the engine's own speed.

The package is a thin, typed layer over the engine the ``rpod`` command line runs: the same
manifests, the same datasets bit for bit, the same errors. Frames are polars frames (``to_pandas``
where pandas is wanted).

    >>> import rpod
    >>> ds = rpod.run({"name": "demo", "seed": 1,
    ...                "scenario": [{"maneuver": "nmc", "size_km": [1, 10, 100],
    ...                              "impulses": 16, "altitude_km": 2000}]},
    ...               out="data/runs/demo", force=True, progress=False)
    >>> ds.summary().select("size_km", "dv_mean_mps")           # doctest: +SKIP
    >>> rpod.fly("forced-circle", size_km=10, impulses=16, altitude_km=2000).dv_total_mps

Input errors raise :class:`ManifestError` (a ``ValueError``) carrying ``file``, ``line``, ``key``
and ``why``; a damaged or unsuitable dataset folder raises :class:`DatasetError`; a run that fails
numerically is a row's ``status``, never an exception. The engine runs with the GIL released; Ctrl-C
raises ``KeyboardInterrupt`` once the parts in flight are written, and ``resume=True`` completes
the dataset.
"""

from __future__ import annotations

import io
import os
import pathlib
import re
import sys
import time
from typing import (
    TYPE_CHECKING,
    Any,
    Callable,
    Dict,
    List,
    Mapping,
    NoReturn,
    Optional,
    Sequence,
    Tuple,
    TypeVar,
    Union,
)

import polars as pl

from . import _rpod

if TYPE_CHECKING:
    from typing import ParamSpec

    _P = ParamSpec("_P")
_T = TypeVar("_T")

__all__ = [
    "ENGINE_VERSION",
    "Check",
    "Dataset",
    "DatasetError",
    "Flight",
    "ManifestError",
    "Regression",
    "RpodError",
    "RunReport",
    "check",
    "fly",
    "lincov",
    "open",
    "plot",
    "regress",
    "report",
    "run",
    "sensitivity",
]

#: The engine's version: datasets record it, and runs match bit for bit only within one version.
ENGINE_VERSION: str = _rpod.ENGINE_VERSION
__version__ = ENGINE_VERSION

#: A manifest: a path to a TOML file, a TOML string, or a dict nested as the TOML is.
ManifestLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
#: A progress callback: ``(runs_done, runs_total, finished)``, called about ten times a second.
ProgressCallback = Callable[[int, int, bool], None]
PathLike = Union[str, "os.PathLike[str]"]


class RpodError(Exception):
    """An engine error; ``exit_status`` is the command line's for the same error."""

    def __init__(self, message: str, exit_status: int = 3) -> None:
        super().__init__(message)
        self.message = message
        self.exit_status = exit_status


class ManifestError(RpodError, ValueError):
    """Bad input: a manifest (file, line and key where known) or an argument (``key``)."""

    def __init__(
        self,
        message: str,
        file: Optional[str] = None,
        line: Optional[int] = None,
        key: Optional[str] = None,
        why: Optional[str] = None,
        exit_status: int = 2,
    ) -> None:
        super().__init__(message, exit_status)
        self.file = file
        self.line = line
        self.key = key
        self.why = why if why is not None else message


class DatasetError(RpodError):
    """A dataset folder that does not fit: damaged, another experiment's, present without ``force``."""

    def __init__(self, message: str, dir: Optional[str] = None, exit_status: int = 2) -> None:
        super().__init__(message, exit_status)
        self.dir = dir


def _raise(f: BaseException) -> NoReturn:
    kind, message, file, line, key, why, status, dir = f.args
    if kind == "input":
        raise ManifestError(message, file, line, key, why, status) from None
    if kind == "dataset":
        raise DatasetError(message, dir, status) from None
    raise RpodError(message, status) from None


def _plain(value: Any, key: str) -> Any:
    """``value`` in the types a manifest holds: NumPy arrays and scalars, tuples and other
    sequences and mappings become lists, numbers and dicts."""
    if isinstance(value, Mapping):
        return {k: _plain(v, f"{key}.{k}" if key else str(k)) for k, v in value.items()}
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):
        return value.tolist()
    if isinstance(value, Sequence) and not isinstance(value, (str, bytes)):
        return [_plain(v, key) for v in value]
    return value


def _count(value: Any, key: str, least: int) -> int:
    """An integer argument of at least ``least``, or a ManifestError naming it."""
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ManifestError(
            f"key `{key}`: `{value!r}` is not an integer of at least {least}",
            key=key,
            why=f"`{value!r}` is not an integer of at least {least}",
        )
    return value


def _source(manifest: ManifestLike) -> Tuple[Optional[str], Optional[str], str, bool]:
    """(path, text, label, lines): how the engine is to read ``manifest``."""
    if isinstance(manifest, Mapping):
        text = _call(_rpod.dict_to_toml, _plain(manifest, ""))
        # The TOML made from a dict has line numbers of its own: errors name the key alone.
        return None, text, "<dict>", False
    if isinstance(manifest, str) and ("\n" in manifest or not _looks_like_path(manifest)):
        return None, manifest, "<string>", True
    if isinstance(manifest, (str, os.PathLike)):
        return os.fspath(manifest), None, os.fspath(manifest), True
    raise ManifestError(
        f"a manifest is a path, a TOML string or a dict, not {type(manifest).__name__}",
        key="manifest",
    )


def _looks_like_path(s: str) -> bool:
    return os.path.exists(s) or s.endswith(".toml") or "=" not in s


class RunReport:
    """What a sweep did: runs flown, skipped (already there), failed, legs and wall time."""

    runs_total: int
    runs_bounded: bool
    runs_done: int
    runs_skipped: int
    failed: int
    legs: int
    elapsed_s: float
    complete: bool
    healed: List[str]

    def __init__(self, d: Dict[str, Any]) -> None:
        self.__dict__.update(d)

    def __repr__(self) -> str:
        return (
            f"RunReport({self.runs_done} runs, {self.failed} failed, {self.runs_skipped} already "
            f"there, {self.elapsed_s:.2f} s, complete={self.complete})"
        )


_PART = re.compile(r"part-\d{6}\.parquet")


class Dataset:
    """A dataset folder, verified when opened: every part checked against its own record."""

    path: pathlib.Path
    #: The sweep's report where this dataset was just written by :func:`run`.
    report: Optional[RunReport]

    def __init__(self, info: Dict[str, Any], report: Optional[RunReport] = None) -> None:
        self._info = info
        self.path = pathlib.Path(info["root"])
        self.report = report

    def __repr__(self) -> str:
        state = "complete" if self.complete else "partial"
        return f"rpod.Dataset({str(self.path)!r}, {self.run_count} runs, {state})"

    @property
    def manifest(self) -> Dict[str, Any]:
        """The experiment as a dict, nested as its TOML is (without the engine's own notes)."""
        return _call(_rpod.toml_to_dict, self.manifest_text)

    @property
    def manifest_text(self) -> str:
        """The experiment's TOML."""
        text: str = self._info["manifest_text"]
        return text

    @property
    def complete(self) -> bool:
        """Whether every run of the experiment is in (and its summary built)."""
        return bool(pathlib.Path(self.path, "COMPLETE").exists())

    @property
    def run_count(self) -> int:
        """The experiment's runs (with a stopping rule, at most)."""
        n: int = self._info["runs"]
        return n

    def runs(self) -> pl.LazyFrame:
        """Every run's row, lazily over the part files: ``.filter(...).collect()`` reads only what it needs."""
        runs = self.path / "runs"
        # The engine's part names exactly (a copy or a stray file beside them is no part), and no
        # glob: a folder may have brackets in its name.
        parts = sorted(p for p in runs.glob("*.parquet") if _PART.fullmatch(p.name)) if runs.is_dir() else []
        if not parts:
            raise DatasetError(f"{self.path} holds no runs (a summary kept without them?)", str(self.path))
        return pl.scan_parquet([str(p) for p in parts], glob=False)

    def summary(self, rebuild: bool = False) -> pl.DataFrame:
        """The per-cell table (``summary.parquet``), built from the parts present where absent or asked."""
        p = pathlib.Path(self._info["summary_path"])
        if rebuild or not p.exists():
            _call(_rpod.summarize, str(self.path))
        return pl.read_parquet(p)

    def trends(self) -> pl.DataFrame:
        """The power-law fits of Δv against size (``trends.parquet``)."""
        p = pathlib.Path(self._info["trends_path"])
        if not p.exists():
            _call(_rpod.summarize, str(self.path))
        return pl.read_parquet(p)

    def budgets(self) -> pl.DataFrame:
        """Each Δv budget held against the cells' runs (``budgets.parquet``), where the manifest sets several."""
        return self._table("budgets_path")

    def lincov(self) -> pl.DataFrame:
        """The linear covariance written by :func:`lincov` into this folder (``lincov.parquet``)."""
        return self._table("lincov_path")

    def sensitivity(self) -> pl.DataFrame:
        """The error budget (Sobol indices per random source): computed and written, as ``rpod sensitivity``."""
        return sensitivity(self.path)

    def _table(self, key: str) -> pl.DataFrame:
        p = pathlib.Path(self._info[key])
        if not p.exists():
            raise DatasetError(f"{self.path} has no {p.name}", str(self.path))
        return pl.read_parquet(p)

    def to_pandas(self, table: str = "summary") -> Any:
        """A table as a pandas DataFrame: ``"runs"``, ``"summary"``, ``"trends"``, ``"budgets"`` or ``"lincov"``."""
        frames: Dict[str, Callable[[], pl.DataFrame]] = {
            "runs": lambda: self.runs().collect(),
            "summary": self.summary,
            "trends": self.trends,
            "budgets": self.budgets,
            "lincov": self.lincov,
        }
        if table not in frames:
            raise ManifestError(f"no table {table!r}: one of {sorted(frames)}", key="table")
        return frames[table]().to_pandas()

    def replay(self, run: int) -> Flight:
        """Run ``run`` flown again from its seed, every burn recorded (``rpod replay``)."""
        return Flight(_call(_rpod.replay, str(self.path), _count(run, "run", 0)))

    def plot(self) -> List[pathlib.Path]:
        """Every figure ``rpod plot`` draws for this dataset, into ``plots/``."""
        return plot(self.path)

    def write_report(self, baseline: Optional[PathLike] = None) -> pathlib.Path:
        """Writes the dataset's HTML report (``rpod report``), against ``baseline`` where given."""
        return report(self.path, baseline)


class Flight:
    """One run flown: its result and, in :attr:`burns`, every burn (SI units, Hill axes)."""

    run: int
    cell: int
    scenario: int
    maneuver: str
    impulses: int
    altitude_km: float
    #: ``"ok"`` or why the flight stopped (the dataset's ``status``).
    status: str
    reason: Optional[str]
    dv_total_mps: Optional[float]
    dv_max_mps: Optional[float]
    miss_m: Optional[float]
    range_min_m: Optional[float]
    range_min_t_s: Optional[float]
    rc_separation_min_m: Optional[float]
    #: The dataset's own ``dv_total_mps`` for the run, where replayed from a dataset.
    dataset_dv_total_mps: Optional[float]

    def __init__(self, d: Dict[str, Any]) -> None:
        self._columns: Dict[str, List[float]] = d.pop("burns")
        self._burns: Optional[pl.DataFrame] = None
        self.reason = self.dv_total_mps = self.dv_max_mps = self.miss_m = None
        self.range_min_m = self.range_min_t_s = self.rc_separation_min_m = None
        self.dataset_dv_total_mps = None
        self.__dict__.update(d)

    @property
    def burns(self) -> pl.DataFrame:
        """Every burn: ``t_s``; the true state ``x_m`` … ``vz_mps``; the navigated ``nav_x_m`` …
        ``nav_vz_mps``; the commanded ``cmd_x_mps`` … and executed ``exec_x_mps`` … Δv, with
        their magnitudes ``cmd_mps`` and ``dv_mps`` (whose sum is ``dv_total_mps``)."""
        if self._burns is None:
            schema = {k: (pl.UInt32 if k == "burn" else pl.Float64) for k in self._columns}
            self._burns = pl.DataFrame(self._columns, schema=schema)
        return self._burns

    def __repr__(self) -> str:
        dv = "failed" if self.dv_total_mps is None else f"dv_total {self.dv_total_mps:.6f} m/s"
        return (
            f"rpod.Flight(run {self.run}: {self.maneuver} {self.impulses} burns at "
            f"{self.altitude_km:g} km, {self.status}, {dv})"
        )


class Check:
    """A manifest validated (``rpod check``): its cells, run count and stopping rules."""

    name: str
    seed: int
    scenarios: int
    cells: int
    #: Runs in all (with a stopping rule, at most: see :attr:`runs_bounded`).
    runs: int
    runs_bounded: bool
    #: Each scenario's stopping rule in words, or None.
    stopping: List[Optional[str]]
    #: The cells as ``rpod check`` prints them.
    text: str
    #: The cells as a frame.
    table: pl.DataFrame

    def __init__(self, d: Dict[str, Any]) -> None:
        d["table"] = pl.read_parquet(io.BytesIO(d["table"]))
        self.__dict__.update(d)

    def __repr__(self) -> str:
        most = "at most " if self.runs_bounded else ""
        return f"rpod.Check({self.name!r}: {self.scenarios} scenarios, {self.cells} cells, {most}{self.runs} runs)"

    def __str__(self) -> str:
        return self.text


class Regression:
    """Two datasets compared (``rpod regress``); ``passed`` where nothing moved."""

    cells: int
    tests: int
    #: The changes beyond tolerance: scope, cell (None for a trend), metric, baseline, candidate,
    #: change, p_adjusted.
    findings: pl.DataFrame
    notes: List[str]
    #: The report ``rpod regress`` prints.
    report: str

    def __init__(self, d: Dict[str, Any]) -> None:
        schema = {
            "scope": pl.Utf8,
            "cell": pl.UInt32,
            "metric": pl.Utf8,
            "baseline": pl.Float64,
            "candidate": pl.Float64,
            "change": pl.Float64,
            "p_adjusted": pl.Float64,
        }
        d["findings"] = pl.DataFrame(d["findings"], schema=schema)
        self.__dict__.update(d)

    @property
    def passed(self) -> bool:
        """Nothing moved beyond tolerance."""
        return self.findings.height == 0

    @property
    def exit_status(self) -> int:
        """The command line's: 0 where nothing moved, 1 where something did."""
        return 0 if self.passed else 1

    def __repr__(self) -> str:
        verdict = "consistent" if self.passed else f"{self.findings.height} findings"
        return f"rpod.Regression({verdict}: {self.tests} tests over {self.cells} cells)"

    def __str__(self) -> str:
        return self.report


def _call(fn: Callable[_P, _T], *args: _P.args, **kwargs: _P.kwargs) -> _T:
    try:
        return fn(*args, **kwargs)
    except _rpod.Failure as f:
        _raise(f)


class _Bar:
    """A progress bar on standard error; in a notebook the carriage return redraws it in place."""

    def __init__(self) -> None:
        self.start = time.monotonic()
        self.done, self.flown_s = 0, 0.0
        # As the command line's: drawn on a terminal or in a notebook's output, not into a log.
        err = sys.stderr
        self.shown = err is not None and (
            err.isatty() or type(err).__module__.startswith("ipykernel")
        )

    def __call__(self, done: int, total: int, finished: bool) -> None:
        if not self.shown or total == 0:
            return
        now = time.monotonic()
        if done != self.done:
            self.done, self.flown_s = done, now - self.start
        filled = int(30 * min(done / total, 1.0))
        rate = done / max(self.flown_s, 1e-9)
        # Once every run is flown the summary is built: the bar says so rather than stand still.
        after = "  writing the summary" if done >= total and not finished else ""
        if finished:
            after = " " * 21  # over the words above
        sys.stderr.write(
            f"\r{'█' * filled}{'░' * (30 - filled)} {done:,}/{total:,} runs  {rate:,.0f} runs/s  "
            f"{now - self.start:.1f} s{after}" + ("\n" if finished else "")
        )
        sys.stderr.flush()


def run(
    manifest: Optional[ManifestLike],
    out: Optional[PathLike] = None,
    *,
    threads: Optional[int] = None,
    shard: Union[str, Tuple[int, int], None] = None,
    resume: bool = False,
    force: bool = False,
    progress: Union[bool, ProgressCallback] = True,
) -> Dataset:
    """Run an experiment and write its dataset (``rpod run``).

    ``manifest`` is a path, a TOML string or a dict nested as the TOML is (a sweep over a
    parameter is a dict comprehension); with ``resume=True`` and ``out`` it may be None (the
    dataset's own copy). ``out`` defaults to ``data/runs/<name>``. ``threads`` (default: the
    command line's), ``shard`` (``"I/N"`` or ``(I, N)``: the I-th of N disjoint slices, for a job
    array), ``resume`` (fly only what is missing, healing damage) and ``force`` (overwrite) are
    the command line's options. ``progress``: a bar on standard error, False for none, or a
    callable ``(done, total, finished)``.

    Ctrl-C raises ``KeyboardInterrupt`` once the parts in flight are written; ``resume=True``
    then completes the dataset to the same bytes as an uninterrupted run.
    """
    src = (None, None, "manifest", True) if manifest is None else _source(manifest)
    if threads is not None:
        threads = _count(threads, "threads", 1)
    if shard is not None and not isinstance(shard, str):
        if not (isinstance(shard, (tuple, list)) and len(shard) == 2):
            raise ManifestError(f"key `shard`: `{shard!r}` is not \"I/N\" nor (I, N)", key="shard",
                                why=f"`{shard!r}` is not \"I/N\" nor (I, N)")
        shard = f"{_count(shard[0], 'shard', 1)}/{_count(shard[1], 'shard', 1)}"
    callback: Optional[ProgressCallback]
    if progress is True:
        callback = _Bar()
    elif progress is False or progress is None:
        callback = None
    else:
        callback = progress
    o = None if out is None else os.fspath(out)
    info, report = _call(
        _rpod.run, src, o, threads, shard, resume, force, callback
    )
    r = RunReport(report)
    for h in r.healed:
        print(f"rpod: {h}", file=sys.stderr)
    return Dataset(info, r)


def open(path: PathLike) -> Dataset:
    """An existing dataset; raises :class:`DatasetError` where any part fails its check."""
    return Dataset(_call(_rpod.open, os.fspath(path)))


def check(manifest: ManifestLike) -> Check:
    """Validate a manifest and describe it (``rpod check``); runs nothing."""
    return Check(_call(_rpod.check, _source(manifest)))


def fly(maneuver: str, *, seed: int = 1, run: int = 0, **parameters: Any) -> Flight:
    """One run flown, with every burn (the notebook's "show me one"): the same numbers as the
    dataset's row of a one-cell manifest of these parameters and as ``rpod replay``.

    ``parameters`` are a scenario's keys (``size_km``, ``impulses``, ``altitude_km``, ``truth``,
    ``guidance``, dispersions, tables such as ``safety`` as dicts); ``seed`` and ``run`` pick the
    draws where something is dispersed.
    """
    run = _count(run, "run", 0)
    m = {
        "name": "fly",
        "seed": seed,
        # One count for every run below it, so that flying run after run parses the manifest once.
        "samples": max(run + 1, _FLY_SAMPLES),
        "scenario": [{"maneuver": maneuver, **parameters}],
    }
    return Flight(_call(_rpod.fly, _call(_rpod.dict_to_toml, _plain(m, "")), run))


_FLY_SAMPLES = 1 << 20


def regress(
    baseline: PathLike,
    candidate: PathLike,
    *,
    alpha: float = 0.01,
    tolerance: float = 0.01,
    spread_tolerance: float = 0.05,
    exponent_tolerance: float = 0.01,
) -> Regression:
    """Compare two datasets' statistics and Δv trends (``rpod regress``)."""
    return Regression(
        _call(
            _rpod.regress,
            os.fspath(baseline),
            os.fspath(candidate),
            alpha,
            tolerance,
            spread_tolerance,
            exponent_tolerance,
        )
    )


def report(
    path: PathLike, baseline: Optional[PathLike] = None, out: Optional[PathLike] = None
) -> pathlib.Path:
    """One self-contained HTML file of the dataset (``rpod report``; default ``DIR/report.html``):
    what ran, the cells, trends, figures and budgets; against ``baseline``, the regression's verdict
    at its top (:func:`regress` gives it as values)."""
    b = None if baseline is None else os.fspath(baseline)
    o = None if out is None else os.fspath(out)
    file, _, _ = _call(_rpod.report, os.fspath(path), b, o)
    return pathlib.Path(file)


def sensitivity(path: PathLike) -> pl.DataFrame:
    """The error budget of a dataset run with ``sensitivity = true``, written to ``sensitivity.parquet``."""
    return pl.read_parquet(io.BytesIO(_call(_rpod.sensitivity, os.fspath(path))))


def lincov(manifest: ManifestLike, out: Optional[PathLike] = None) -> pl.DataFrame:
    """Linear covariance of the manifest's CW-guided cells, written to ``OUT/lincov.parquet``."""
    o = None if out is None else os.fspath(out)
    frame, _ = _call(_rpod.lincov, _source(manifest), o)
    return pl.read_parquet(io.BytesIO(frame))


def plot(path: PathLike) -> List[pathlib.Path]:
    """Every figure ``rpod plot`` draws for the dataset (PNG and SVG into ``plots/``)."""
    files, notes = _call(_rpod.plot, os.fspath(path))
    for n in notes:
        print(f"({n})", file=sys.stderr)
    return [pathlib.Path(f) for f in files]
