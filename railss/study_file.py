"""Study files: a parameter study described in TOML, run into a directory of results.

:func:`load_study_spec` reads and checks the file (the format: docs/study.md, "Study files");
:func:`study_report` runs the study (:func:`railss.parameter_study`, resumable in its
directory), and writes the table (CSV and Parquet), the Sobol' indices, the figures and a
short HTML summary rendered from a jinja2 template (``templates/study.html``). A file with
``nonlinear = true`` (and a ``[wheel_rail]`` table) adds the nonlinear critical speed of every
variant, its Sobol' indices and its histogram.
"""

import contextlib
import dataclasses
import math
import tomllib
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

from . import _files, _validate
from .config import defaults
from .designs import (METHODS, check_design_size, design_rows, distributions_of,
                      factorial_design, grid_values, parameter_columns, sample_design)
from .sobol import sobol_analysis
from .stability import critical_speed
from .track import track_psd
from .variants import (check_nonlinear, check_options, check_study_directory,
                       check_study_size, parameter_study, study_lock)
from .vehicle_file import load_vehicle

__all__ = ["StudySpec", "load_study_spec", "study_report"]

_TOP = ("vehicle", "design", "samples", "seed", "chunk_size", "distributions", "grid",
        "critical_speed", "outputs", "nonlinear", "wheel_rail")
_CRITICAL = ("v_min", "v_max", "tol", "n_grid")
_OUTPUTS = ("ride_speeds", "track")


@dataclasses.dataclass(frozen=True)
class StudySpec:
    """A checked study file (:func:`load_study_spec`).

    Attributes
    ----------
    vehicle : Vehicle
        The base vehicle.
    design : str
        ``"saltelli"`` (Sobol' indices), ``"sobol"``, ``"lhs"``, ``"random"`` (over
        :attr:`distributions`) or ``"factorial"`` (over :attr:`grid`).
    samples : int or None
        Number of points (for ``"saltelli"`` the base count N: N (D + 2) variants).
    seed : int
        Seed of the design.
    distributions : dict or None
        ``{parameter: (kind, a, b[, low, high])}`` (:func:`railss.sample_design`).
    grid : dict or None
        ``{parameter: values}`` (:func:`railss.factorial_design`).
    chunk_size : int or None
        Variants per task (default: :data:`railss.variants.CHUNK` or fewer).
    options : dict
        Of :func:`railss.critical_speed`: ``v_min``, ``v_max`` [m/s], ``tol`` [m/s],
        ``n_grid``.
    ride_speeds : tuple of float
        Speeds of the ride index [m/s].
    track : str
        Track class of the ride index (default ``railss.defaults["study.track"]``, "fra5").
    source : str
        The file read.
    nonlinear : dict or None
        ``{"method": ..., "wheel_rail": {...}}`` of :func:`railss.variants.check_nonlinear`
        (``nonlinear = true`` or a method, with the ``[wheel_rail]`` table), or None.
    """

    vehicle: object
    design: str
    samples: int | None
    seed: int
    distributions: dict | None
    grid: dict | None
    chunk_size: int | None
    options: dict
    ride_speeds: tuple
    track: str
    source: str
    nonlinear: dict | None = None

    def design_table(self):
        """The variants: the design's DataFrame, one row per variant."""
        if self.design == "factorial":
            return factorial_design(self.grid)
        return sample_design(self.distributions, self.samples, self.design, seed=self.seed)


def _unknown(keys, valid, where):
    for key in keys:
        if key not in valid:
            hint = _validate.suggest(key, valid)
            raise ValueError(f"{where}unknown key {key!r}{hint} (keys: {', '.join(valid)})")


@contextlib.contextmanager
def _naming(source):
    """A refusal of the checks inside names the study file first (``FILE: ...``)."""
    try:
        yield
    except ValueError as error:  # VehicleError too: its own type, the file in front
        text = str(error)
        if text.startswith(source):
            raise
        raise type(error)(f"{source}: {text}") from None


def _table_of(key):
    return "outputs" if key in _OUTPUTS else "critical_speed"


def load_study_spec(path):
    """Read and check a study file (docs/study.md, "Study files").

    Every setting is checked here, before anything is computed, and a refusal names the
    file and the key: unknown keys (with the closest valid one), values of the wrong type
    (a bool or a string where a number belongs), settings :func:`railss.parameter_study`
    would refuse, and a design too large for the memory limit.

    Parameters
    ----------
    path : path-like
        The TOML file (UTF-8, a byte-order mark allowed). A ``vehicle`` given as a file path
        is relative to the study file.

    Returns
    -------
    StudySpec

    Raises
    ------
    ValueError
        Unreadable TOML, an unknown key, a missing, mistyped or inconsistent entry, a bad
        distribution, a design too large; VehicleError for the vehicle or a parameter name.
    """
    path = Path(path)
    source = str(path)
    with _naming(source):
        return _load(path, source)


def _load(path, source):
    try:  # editors may prepend a byte-order mark: read as vehicle files are
        data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"not valid TOML: {error}") from None
    _unknown(data, _TOP, "")
    for table in ("distributions", "grid", "critical_speed", "outputs", "wheel_rail"):
        if not isinstance(data.get(table, {}), dict):
            raise ValueError(f"[{table}] must be a table")
    _unknown(data.get("critical_speed", {}), _CRITICAL, "[critical_speed] ")
    _unknown(data.get("outputs", {}), _OUTPUTS, "[outputs] ")
    for key in ("vehicle", "design"):
        if key in data and not isinstance(data[key], str):
            raise ValueError(f"{key} must be a string, got {_validate.show(data[key])}")

    vehicle = data.get("vehicle", "seed")
    beside = path.parent / vehicle
    if vehicle.endswith(".toml") or beside.is_file():
        vehicle = beside
    vehicle = load_vehicle(vehicle)

    distributions, grid = data.get("distributions"), data.get("grid")
    if (distributions is None) == (grid is None):
        raise ValueError("give either [distributions] (a sampled design) or [grid] "
                         "(a full-factorial design)")
    design = data.get("design", "saltelli" if distributions is not None else "factorial")
    samples = data.get("samples")
    if grid is not None:
        if design != "factorial":
            raise ValueError(f"a [grid] is a full-factorial design: drop design = "
                             f"{design!r} or give [distributions]")
        if samples is not None:
            raise ValueError(f"a [grid] is a full-factorial design, its size is that "
                             f"of the grid: drop samples = {_validate.show(samples)}")
        for name, values in grid.items():
            if not isinstance(values, (str, list)):
                raise ValueError(f"[grid] {name} must be a list of numbers or "
                                 f"{_validate.RANGE_SYNTAX}, got {_validate.show(values)}")
        # a parameter's values: a list, or the command line's range "START:STOP:N"
        grid = {name: _validate.value_range(values, f"[grid] {name}").tolist()
                if isinstance(values, str) else values for name, values in grid.items()}
        checked = grid_values(grid)  # not the grid itself: its size is checked first
        n_variants, parameters = math.prod(v.size for v in checked.values()), list(checked)
        grid = {name: v.tolist() for name, v in checked.items()}
        hint = "fewer [grid] values"
    else:
        if design not in METHODS:
            raise ValueError(f"design {design!r} is not one of {', '.join(METHODS)}"
                             + _validate.suggest(str(design), METHODS))
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise ValueError(f"samples must be a positive integer (the number of points; for "
                             f"'saltelli' the base count N), got {_validate.show(samples)}")
        for name, spec in distributions.items():
            if not isinstance(spec, list):
                raise ValueError(f"[distributions] {name} must be a list such as "
                                 f"[\"uniform\", low, high], got {_validate.show(spec)}")
        distributions = {name: tuple(spec) for name, spec in distributions.items()}
        distributions_of(distributions)
        parameters = list(distributions)
        n_variants = design_rows(design, samples, len(parameters))
        hint = "fewer samples"
    nonlinear = data.get("nonlinear", False)
    if not isinstance(nonlinear, (bool, str)):
        raise ValueError(f"nonlinear must be true, false or a method ('continuation', "
                         f"'ramp-down'), got {_validate.show(nonlinear)}")
    # an unknown name, with the closest ones; a [wheel_rail] setting only in a nonlinear study
    parameter_columns(parameters, wheel_rail=nonlinear is not False)
    seed = _validate.seed(data.get("seed", 0))
    chunk_size = data.get("chunk_size")
    if chunk_size is not None:
        chunk_size = _validate.count(chunk_size, "chunk_size")
    settings, outputs = data.get("critical_speed", {}), data.get("outputs", {})
    track = outputs.get("track", defaults["study.track"])
    if not isinstance(track, str):
        raise ValueError(f"[outputs] track must be a track class name such as 'fra5', got "
                         f"{_validate.show(track)}")
    try:
        track_psd(track)
    except ValueError as error:
        raise ValueError(f"[outputs] track: {error}") from None
    ride_speeds = outputs.get("ride_speeds", [])
    if not isinstance(ride_speeds, list):
        raise ValueError(f"[outputs] ride_speeds must be a list of speeds [m/s], got "
                         f"{_validate.show(ride_speeds)}")
    name = lambda key: f"[{_table_of(key)}] {key}"  # noqa: E731
    options, ride_speeds, _ = check_options(vehicle, **settings, ride_speeds=ride_speeds,
                                            track=track, name=name)
    # a geometry table file is relative to the study file, as the vehicle is
    nonlinear = check_nonlinear(vehicle, nonlinear, data.get("wheel_rail"), parameters,
                                name=lambda key: "[wheel_rail]" if key == "wheel_rail" else key,
                                folder=path.parent)
    check_study_size(vehicle, n_variants, len(parameters), options, ride_speeds,
                     what="the study", hint=hint, name=name, nonlinear=nonlinear)
    check_design_size(n_variants, len(parameters), hint=hint)
    return StudySpec(vehicle=vehicle, design=design, samples=samples if grid is None else None,
                     seed=seed, distributions=distributions, grid=grid, chunk_size=chunk_size,
                     options={key: options[key] for key in settings}, ride_speeds=ride_speeds,
                     track=track, source=source, nonlinear=nonlinear)


def _influential(table, parameters, indices):
    """The two parameters that matter most: largest total Sobol' index, else largest
    |Spearman rank correlation| with the critical speed."""
    if indices is not None:
        return list(indices.table.sort_values("ST", ascending=False)["parameter"][:2])
    rows = table.dropna(subset=["critical_speed"])
    if len(rows) < 3:
        return list(parameters[:2])
    score = {p: abs(rows[p].corr(rows["critical_speed"], method="spearman")) for p in parameters}
    return sorted(parameters, key=lambda p: -np.nan_to_num(score[p]))[:2]


def _speed_numbers(speeds, what):
    """The spread of a speed column over the variants: count, quantiles, mean, deviation."""
    speeds = speeds.dropna()
    if not len(speeds):
        return []
    rows = [(f"variants with a {what}", f"{len(speeds)}")]
    for name, value in (("minimum", speeds.min()), ("5 % quantile", speeds.quantile(0.05)),
                        ("median", speeds.median()), ("95 % quantile", speeds.quantile(0.95)),
                        ("maximum", speeds.max()), ("mean", speeds.mean()),
                        ("standard deviation", speeds.std())):
        if math.isfinite(value):  # the deviation of one variant is NaN: not shown
            rows.append((f"{what}, {name}", f"{value:.2f} m/s ({value * 3.6:.1f} km/h)"))
    return rows


def _summary_numbers(table):
    rows = _speed_numbers(table["critical_speed"], "critical speed")
    if not rows:
        return []
    if "nonlinear_status" in table.columns:
        counts = table["nonlinear_status"].value_counts()
        rows += [(f"nonlinear critical speed: {status}", f"{count} variants")
                 for status, count in counts.items()]
        rows += _speed_numbers(table["nonlinear_critical_speed"], "nonlinear critical speed")
        gap = table["nonlinear_gap"].dropna()
        if len(gap):
            rows.append(("gap (linear less nonlinear critical speed), median (5-95 %)",
                         f"{gap.median():.2f} m/s ({gap.quantile(0.05):.2f}-"
                         f"{gap.quantile(0.95):.2f})"))
    for column in table.columns:
        if str(column).startswith("ride_index_"):
            ride = table[column].dropna()
            if len(ride):
                rows.append((f"Sperling ride index at {column[11:]} m/s, median (5-95 %)",
                             f"{ride.median():.2f} ({ride.quantile(0.05):.2f}-"
                             f"{ride.quantile(0.95):.2f}), {len(ride)} variants"))
    return rows


def study_report(spec, out, executor=None, workers=None, resume=False, progress=False,
                 command=None):
    """Run a study file into a directory: table, Sobol' indices, figures, HTML summary.

    The variants are computed by :func:`railss.parameter_study` with ``out`` as its study
    directory (each finished chunk written as it completes; ``resume`` continues an
    interrupted run), then ``out`` gets ``study.csv`` and ``study.parquet`` (the table),
    ``sobol_indices.csv`` (design ``"saltelli"``), ``figures/*.png`` and ``summary.html``,
    each written atomically.

    Parameters
    ----------
    spec : StudySpec or path-like
        A checked study file or its path.
    out : path-like
        The study directory: new or empty, or holding this study with ``resume``.
    executor, workers, resume, progress
        Of :func:`railss.parameter_study`.
    command : str, optional
        The command line, shown in the summary.

    Returns
    -------
    pathlib.Path
        ``out/summary.html``.
    """
    if not isinstance(spec, StudySpec):
        spec = load_study_spec(spec)
    # the caller's option: --resume on the command line, else resume=True
    how = "run the same command with --resume" if command is not None else "give resume=True"
    check_study_directory(out, resume, how)  # before the design and its notes; touches nothing
    out = Path(out)
    nominal = critical_speed(spec.vehicle, **spec.options)  # the base vehicle, for the page
    with study_lock(out):  # the whole run: its table and figures are one run's too
        check_study_directory(out, resume, how)  # again: no other run can change it now
        return _report(spec, out, executor, workers, resume, progress, command, nominal)


def _report(spec, out, executor, workers, resume, progress, command, nominal):
    import jinja2
    import matplotlib.pyplot as plt

    from .variants_plot import (critical_speed_histogram_plot, critical_speed_scatter_plot,
                                sobol_indices_plot)

    design = _design(spec)
    nonlinear = {} if spec.nonlinear is None else dict(
        nonlinear=spec.nonlinear["method"], wheel_rail=spec.nonlinear["wheel_rail"])
    study = parameter_study(spec.vehicle, design, executor, workers=workers,
                            chunk_size=spec.chunk_size, out=out, resume=resume,
                            ride_speeds=spec.ride_speeds, track=spec.track, progress=progress,
                            **spec.options, **nonlinear)
    table = study.to_pandas()
    _files.write_with(out / "study.csv", lambda p: table.to_csv(p, index=False))
    _files.write_with(out / "study.parquet", table.to_parquet)

    indices, indices_note = None, None
    if spec.design == "saltelli":
        try:
            indices = sobol_analysis(table, spec.distributions)
        except ValueError as error:
            indices_note = f"Sobol' indices not computed: {error}"
        else:
            _files.write_with(out / "sobol_indices.csv",
                              lambda p: indices.to_pandas().to_csv(p, index=False))
    nonlinear_indices = None  # of the nonlinear critical speed: a figure and a file
    if spec.design == "saltelli" and spec.nonlinear is not None:
        try:
            nonlinear_indices = sobol_analysis(table, spec.distributions,
                                               output="nonlinear_critical_speed")
        except ValueError as error:
            indices_note = " ".join(filter(None, [
                indices_note, f"Sobol' indices of the nonlinear critical speed not computed: "
                              f"{error}"]))
        else:
            _files.write_with(out / "sobol_indices_nonlinear.csv",
                              lambda p: nonlinear_indices.to_pandas().to_csv(p, index=False))

    figures_dir = out / "figures"
    figures_dir.mkdir(exist_ok=True)
    parameters = list(design.columns)
    figures = {"critical_speed_histogram.png": (
        critical_speed_histogram_plot(table), "Critical speed over the variants")}
    if indices is not None:
        figures["sobol_indices.png"] = (sobol_indices_plot(indices),
                                        "First and total Sobol' indices of the critical speed")
    if spec.nonlinear is not None:
        figures["nonlinear_critical_speed_histogram.png"] = (
            critical_speed_histogram_plot(table, column="nonlinear_critical_speed"),
            f"Nonlinear critical speed ({spec.nonlinear['method']}) over the variants")
    if nonlinear_indices is not None:
        figures["sobol_indices_nonlinear.png"] = (
            sobol_indices_plot(nonlinear_indices),
            "First and total Sobol' indices of the nonlinear critical speed")
    if table["critical_speed"].notna().any():
        top = _influential(table, parameters, indices)
        figures["critical_speed_scatter.png"] = (
            critical_speed_scatter_plot(table, top),
            f"Critical speed against {' and '.join(top)}")
    for name, (figure, _) in figures.items():
        _files.write_with(figures_dir / name,
                     lambda p, f=figure: f.savefig(p, dpi=120, bbox_inches="tight"))
        plt.close(figure)

    environment = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    template = environment.from_string(
        (resources.files("railss") / "templates" / "study.html").read_text(encoding="utf-8"))
    errors = table["error"].dropna()
    page = template.render(
        vehicle=spec.vehicle.name, source=spec.source, command=command, design=spec.design,
        n_variants=len(table), parameters=[(p, _distribution_text(spec, p)) for p in parameters],
        statuses=table["status"].value_counts().to_dict(),
        nominal=[line.strip() for line in str(nominal).splitlines() if line.strip()],
        numbers=_summary_numbers(table), indices=None if indices is None else [
            (row.parameter, f"{row.S1:.3f} ± {row.S1_conf:.3f}",
             f"{row.ST:.3f} ± {row.ST_conf:.3f}") for row in indices.table.itertuples()],
        indices_note=indices_note, figures=[(f"figures/{n}", c) for n, (_, c) in figures.items()],
        errors=[(str(i), e) for i, e in errors.head(10).items()], n_errors=len(errors),
        computed=study.computed, resumed=study.resumed,
        files=[f for f in ("study.csv", "study.parquet", "sobol_indices.csv",
                           "sobol_indices_nonlinear.csv") if (out / f).is_file()])
    return _files.write_with(out / "summary.html",
                        lambda p: Path(p).write_text(page, encoding="utf-8"))


def _design(spec):
    """The spec's design table; scipy's (and SALib's) note on a sample count that is not a
    power of 2 becomes railss's, naming the study file's key."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        design = spec.design_table()
    for warning in caught:
        text = str(warning.message)
        if "power of 2" in text or "2^n" in text:
            n = spec.samples
            near = 2 ** max(0, round(math.log2(n)))
            warnings.warn(f"{spec.source}: samples = {n} is not a power of 2: Sobol' points "
                          f"lose their balance (use e.g. samples = {near})", stacklevel=3)
        else:
            warnings.warn_explicit(warning.message, warning.category, warning.filename,
                                   warning.lineno)
    return design


def _distribution_text(spec, parameter):
    if spec.grid is not None:
        return "values " + ", ".join(f"{v:g}" for v in spec.grid[parameter])
    kind, *numbers = spec.distributions[parameter]
    return f"{kind} " + ", ".join(f"{v:g}" for v in numbers)

