"""Parameter studies: the critical speed (and ride index) of many vehicle variants.

:func:`parameter_study` evaluates one vehicle variant per row of a design
(:mod:`railss.designs`) in chunks of a few hundred variants, each chunk one task on an
executor: local processes by default, any ``concurrent.futures.Executor``, or a
``dask.distributed.Client``. A variant is evaluated by the same code wherever it runs, with
one BLAS thread, so the results do not depend on the executor. With a study directory every
finished chunk is written as it completes, and a study resumes from what is there
(docs/study.md, "Chunks, executors and resume"). The result is a :class:`ParameterStudy`.
Its two steps a caller (or a test) may replace: :func:`variant_critical_speed`, the one place
a study chooses the critical-speed method, and :func:`local_pool`, the local executor.
"""

import concurrent.futures as cf
import dataclasses
import json
import math
import multiprocessing
import shutil
import signal
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from . import _dense, _files, _validate
from ._progress import progress_bar
from ._results import ResultTable
from .config import defaults
from .designs import factorial_design, parameter_columns
from .response import ride_index
from .stability import critical_speed
from .track import track_psd
from .vehicle_file import load_vehicle, vehicle_from_dict

__all__ = ["RESULT_COLUMNS", "ParameterStudy", "parameter_study", "variant_critical_speed",
           "local_pool"]

#: The result columns of every variant; ``ride_index_<speed>`` columns follow, then ``error``.
RESULT_COLUMNS = ("critical_speed", "frequency", "wavelength", "mode", "status")
#: Most variants in one task: few enough to lose little when a worker dies, enough that the
#: task overhead (milliseconds) is small against the chunk (about 2 s at 9 ms a variant).
CHUNK = 200
#: Times a chunk is tried, and times the local process pool is rebuilt, before a study stops.
ATTEMPTS = 3
#: Format of a study directory's manifest.
FORMAT = 1

_TEXT = ("mode", "status", "error")

#: The exit code of a spawned worker that found itself re-running the main script's study.
RERUN_EXIT = 87
#: What a study says when its spawned workers re-ran the script that started it.
RERUN_MESSAGE = ("the worker processes re-ran this script (they are spawned and import it): "
                 "put the study under if __name__ == '__main__': and run it again")


class _ScriptRerun(RuntimeError):
    """The workers of a study re-ran the main script: it lacks the ``__main__`` guard."""


def _rerun_by_a_worker():
    """True in a spawned process that is importing the main script (spawn runs its top level
    as ``__mp_main__`` in every new process): a study there is the script's own, started
    again because it is not under ``if __name__ == "__main__":``. (multiprocessing alone
    names a module ``__mp_main__``; its parent_process() is not yet set while it imports.)"""
    if "__mp_main__" not in sys.modules:
        return False
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "<module>" and frame.f_globals.get("__name__") == "__mp_main__":
            return True
        frame = frame.f_back
    return False


def _rerun_exit(processes):
    """Whether a worker of ``processes`` stopped with :data:`RERUN_EXIT`."""
    for process in processes:
        process.join(0.5)
        if process.exitcode == RERUN_EXIT:
            return True
    return False


@dataclasses.dataclass(frozen=True, eq=False)
class ParameterStudy(ResultTable):
    """The variants of :func:`parameter_study`: their samples and results, one row each.

    Not a DataFrame: ``study["critical_speed"]`` (a column of :attr:`table`) and
    ``len(study)`` (its rows) work, anything else DataFrame-like goes through :attr:`table`
    or :meth:`to_pandas`.

    Attributes
    ----------
    table : pandas.DataFrame
        The sample columns, then the results (columns in :func:`parameter_study`); the index
        is that of the samples.
    vehicle : str
        Name of the base vehicle.
    computed : int
        Variants computed by this call.
    resumed : int
        Variants read back from the study directory (``out``).
    """

    vehicle: str
    computed: int
    resumed: int

    def to_pandas(self):
        """The samples and results as a new DataFrame (the index of the samples); it needs no
        context columns: the plots read only its columns."""
        return self.table.copy()

    def plot(self, **kwargs):
        """Plot with :func:`railss.variants_plot.critical_speed_histogram_plot`; returns its
        Figure."""
        from .variants_plot import critical_speed_histogram_plot  # the one upward import

        return critical_speed_histogram_plot(self, **kwargs)


def variant_critical_speed(vehicle, options):
    """The critical speed of one variant: the one place a study chooses the method.

    Parameter studies use the fast grid search refined by Newton's method (about five times
    cheaper than the exact crossings, docs/stability.md "Critical speed") unless the caller's
    options name a ``method``.
    """
    return critical_speed(vehicle, **{"method": "grid", **options})


def _ride_column(speed):
    return f"ride_index_{speed:g}"


def _columns(ride_speeds):
    return [*RESULT_COLUMNS, *map(_ride_column, ride_speeds), "error"]


def _evaluate(vehicle, changes, options, ride_speeds, track):
    """The results of one variant as a dict; an error goes into its row, never raised."""
    row = dict.fromkeys(_columns(ride_speeds), math.nan)
    row.update(mode=None, status="invalid", error=None)
    try:
        variant = vehicle.replace(**changes)
        result = variant_critical_speed(variant, options)
    except (ValueError, ArithmeticError) as error:  # VehicleError is a ValueError
        row["error"] = str(error)
        return row
    row.update(result.to_row())
    for speed in ride_speeds:
        # No stationary response where the variant is unstable: NaN, not an error.
        if any(start <= speed <= end for start, end in result.intervals):
            continue
        try:
            row[_ride_column(speed)] = ride_index(variant, speed, track)
        except (ValueError, ArithmeticError) as error:
            row["error"] = row["error"] or f"ride index at {speed:g} m/s: {error}"
    return row


def _run_chunk(vehicle, columns, start, values, options, ride_speeds, track):
    """Evaluate rows ``start, start + 1, ...`` of a design: one task (runs in a worker).

    ``vehicle`` is the dict of :meth:`Vehicle.to_dict` (a Vehicle's notes do not pickle).
    One BLAS thread, wherever this runs: the same arithmetic on every executor.
    """
    vehicle = vehicle_from_dict(vehicle)
    names = parameter_columns(columns)
    with _dense.single_threaded_blas():
        rows = [_evaluate(vehicle, {n: float(x) for c, x in zip(columns, row) for n in names[c]},
                          options, ride_speeds, track) for row in values]
    frame = pd.DataFrame(rows, columns=_columns(ride_speeds),
                         index=pd.RangeIndex(start, start + len(rows)))
    return _typed(frame)


def _typed(frame):
    """Floats as float64, text as pandas' ``string`` (missing: NA), whatever the source."""
    return frame.astype({c: (pd.StringDtype() if c in _TEXT else "float64")
                         for c in frame.columns})


def _ignore_interrupt():
    # Ctrl-C reaches the whole process group: the study (not each worker) handles it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def local_pool(workers):
    # spawn: a fresh interpreter per worker, never a fork of a process that runs threads.
    return cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=_ignore_interrupt)


def _is_dask_client(executor):
    return hasattr(executor, "get_executor") and hasattr(executor, "nthreads")


def _workers_of(executor, workers):
    if executor is None:
        return workers
    if _is_dask_client(executor):
        return max(1, sum(executor.nthreads().values()))
    return getattr(executor, "_max_workers", None) or _dense.cores()


# -- the study directory ----------------------------------------------------------------------
class _Store:
    """A study directory: ``study.json`` (what is computed), ``samples.parquet`` and one
    ``chunks/chunk-NNNNNN.parquet`` per finished chunk, each written atomically."""

    def __init__(self, path, manifest, samples, resume):
        self.path = Path(path)
        self.chunks = self.path / "chunks"
        self.fresh = self.made = False
        manifest_path = self.path / "study.json"
        if manifest_path.is_file():
            stored = json.loads(manifest_path.read_text())
            if not resume:
                done = sum(len(pd.read_parquet(p)) for p in self.chunks.glob("chunk-*.parquet"))
                raise FileExistsError(
                    f"{self.path} holds a parameter study already ({done} of "
                    f"{stored.get('n_variants')} variants done): resume it (resume=True; "
                    f"railss study --resume), or choose another directory")
            self._check(stored, manifest, samples)
            self.chunk_size = stored["chunk_size"]
            _files.clean_stale(self.chunks / "*")  # from a process killed mid-write
            return
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"{self.path} is not empty and holds no parameter study: "
                                  f"nothing is written over it; choose another directory")
        self.made = not self.path.exists()
        self.fresh = True
        self.chunks.mkdir(parents=True, exist_ok=True)
        self.chunk_size = manifest["chunk_size"]
        _files.write_with(self.path / "samples.parquet", samples.to_parquet)
        _files.write_with(manifest_path, lambda p: Path(p).write_text(json.dumps(manifest, indent=1)))

    def _check(self, stored, manifest, samples):
        fresh = json.loads(json.dumps(manifest))
        changed = [k for k in fresh if k != "chunk_size" and stored.get(k) != fresh[k]]
        if changed:
            raise ValueError(f"{self.path} holds a different study (its {', '.join(changed)} "
                             f"differ): resume it with the same vehicle, design and options, "
                             f"or choose another directory")
        before = pd.read_parquet(self.path / "samples.parquet")
        if not (list(before.columns) == list(samples.columns) and before.index.equals(
                samples.index) and np.array_equal(before.to_numpy(), samples.to_numpy(),
                                                  equal_nan=True)):
            raise ValueError(f"{self.path} holds a study of different samples: resume it with "
                             f"the same design (the same seed), or choose another directory")

    def _file(self, index):
        return self.chunks / f"chunk-{index:06d}.parquet"

    def load(self, index, rows):
        """The stored results of chunk ``index`` if complete (``rows`` long), else None."""
        path = self._file(index)
        if not path.is_file():
            return None
        try:
            frame = pd.read_parquet(path)
        except (OSError, ValueError):  # unreadable: computed again and written over
            return None
        return _typed(frame) if len(frame) == rows else None

    def save(self, index, frame):
        _files.write_with(self._file(index), frame.to_parquet)

    def discard(self):
        """Remove a study directory this call began (an empty one given stays, emptied)."""
        if not self.fresh:
            return
        if self.made:
            shutil.rmtree(self.path, ignore_errors=True)
            return
        shutil.rmtree(self.chunks, ignore_errors=True)
        for name in ("samples.parquet", "study.json"):
            (self.path / name).unlink(missing_ok=True)


# -- execution --------------------------------------------------------------------------------
def _execute(tasks, executor, workers, done, progress):
    """Run ``tasks`` ``{index: (function, args, rows)}``; ``done(index, result)`` as each ends.

    A chunk whose task fails is submitted again (at most :data:`ATTEMPTS` times); when a
    worker of the local pool dies the pool is rebuilt and the unfinished chunks resubmitted;
    dask re-runs the tasks of a worker that died by itself, and retries failed ones.
    """
    own = executor is None
    if own:
        pool = local_pool(workers)
    elif _is_dask_client(executor):
        pool = executor.get_executor(pure=False, retries=ATTEMPTS - 1)
    else:
        pool = executor
    pending, attempts, rebuilds = {}, dict.fromkeys(tasks, 0), 0
    processes = {}  # of a process pool: a worker's exit code says why it broke

    def submit(index):
        function, args, _ = tasks[index]
        attempts[index] += 1
        pending[pool.submit(function, *args)] = index
        processes.update(getattr(pool, "_processes", None) or {})  # no public API

    try:
        for index in tasks:
            submit(index)
        while pending:
            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            lost = []
            for future in finished:
                index = pending.pop(future)
                try:
                    result = future.result()
                except cf.BrokenExecutor:
                    lost.append(index)  # a worker died: not necessarily this chunk's fault
                    continue
                except Exception as error:
                    if attempts[index] >= ATTEMPTS:
                        raise RuntimeError(f"chunk {index} failed {attempts[index]} times; the "
                                           f"finished chunks are kept: {error}") from error
                    submit(index)
                    continue
                done(index, result)
                progress(tasks[index][2])
            if lost:
                if _rerun_exit(processes.values()):
                    raise _ScriptRerun(RERUN_MESSAGE)
                if not own or rebuilds >= ATTEMPTS:
                    raise RuntimeError("the executor broke (a worker died); the finished chunks "
                                       "are kept: resume the study")
                rebuilds += 1
                _stop(pool)
                pool = local_pool(workers)
                processes.clear()
                again = sorted(lost + list(pending.values()))
                pending.clear()
                for index in again:
                    attempts[index] -= 1  # a rebuild is not counted against the chunk
                    submit(index)
    except BaseException:
        for future in pending:
            future.cancel()
        if own:
            _stop(pool)
        raise
    if own:
        pool.shutdown()


def _stop(pool):
    """Stop a local pool now, its running chunks too (Ctrl-C should not wait for them)."""
    processes = list(getattr(pool, "_processes", {}).values())  # no public API before 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()


def _check_samples(samples):
    if isinstance(samples, pd.DataFrame):
        frame = samples.copy()
    elif isinstance(samples, Mapping):
        frame = factorial_design(samples)
    else:
        raise TypeError(f"samples must be a DataFrame (one row per variant) or a mapping of "
                        f"values (a full-factorial grid), got {type(samples).__name__}")
    frame.columns = [str(c) for c in frame.columns]
    parameter_columns(frame.columns)
    if not len(frame):
        raise ValueError("samples has no rows: nothing to study")
    for column in frame.columns:
        try:
            frame[column] = frame[column].astype("float64")
        except (TypeError, ValueError):
            raise ValueError(f"samples column {column!r} is not numeric") from None
    return frame


def parameter_study(vehicle, samples, executor=None, *, workers=None, chunk_size=None,
                    out=None, resume=False, ride_speeds=(), track=None, v_min=None,
                    v_max=None, tol=None, n_grid=None, progress=False):
    """The critical speed (and ride index) of every vehicle variant of a design.

    Each row of ``samples`` is a variant: the vehicle with that row's parameter values. Its
    critical speed is :func:`railss.critical_speed`'s and its ride index
    :func:`railss.ride_index`'s, evaluated in chunks of variants on ``executor``
    (docs/study.md; docs/stability.md, "Critical speed", for the critical speed).

    Parameters
    ----------
    vehicle : Vehicle or str
        The base vehicle: a Vehicle, a preset name or a TOML file path.
    samples : pandas.DataFrame or mapping
        One row per variant, one column per numeric parameter in its unit
        (:data:`railss.vehicle.PARAMETER_UNITS`; ``"k_px=k_py"`` sets both), e.g. from
        :func:`railss.sample_design`; a mapping ``{parameter: values}`` is the full-factorial
        grid of :func:`railss.factorial_design`.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where the chunks run. Default: ``workers`` local processes (spawned, one BLAS thread
        each; a script keeps its code under ``if __name__ == "__main__":``). A dask Client
        re-runs the chunks of a worker that dies; a process pool of railss's own is rebuilt
        when one of its workers dies.
    workers : int, optional
        Number of local processes when ``executor`` is None (default: the usable cores).
    chunk_size : int, optional
        Variants per task (default: :data:`CHUNK`, fewer for small studies so that every
        worker has chunks). A resumed study keeps the chunk size it was started with.
    out : path-like, optional
        Study directory: every finished chunk is written there as it completes. It must be
        new or empty, or hold this same study and ``resume`` be True.
    resume : bool
        Continue the study in ``out``: only the chunks not there are computed.
    ride_speeds : sequence of float
        Speeds of Sperling's ride index [m/s], each > 0 (default: none; each costs about ten
        critical speeds).
    track : str, optional
        Track PSD class of the ride index (:func:`railss.track_psd`; default
        ``railss.defaults["study.track"]``, "fra5").
    v_min, v_max, tol, n_grid
        Of :func:`railss.critical_speed`'s grid method: speed range [m/s], tolerance [m/s],
        grid size (defaults ``railss.defaults["critical_speed.v_min"]``, ``[".v_max"]``,
        ``[".tol"]`` and ``["parameter_study.n_grid"]``, 24 speeds: a step of 6.5 m/s over
        1-150 m/s, finer than the single call's, since no one looks at each variant).
    progress : bool or None
        A progress bar on stderr (variants done, rate, time left): True always, False
        (default) never, None only when stderr is a terminal.

    Returns
    -------
    ParameterStudy
        ``vehicle``, ``computed`` and ``resumed`` (variants computed now and read back from
        ``out``), and its :attr:`~ParameterStudy.table`: the sample columns, then
        ``critical_speed`` [m/s], ``frequency`` [Hz] and
        ``wavelength`` [m] of the crossing (NaN unless ``status`` is ``"critical"``),
        ``mode``, ``status`` (``"critical"``, ``"stable"``, ``"unstable"``, or ``"invalid"``
        for a variant whose parameters are invalid), ``ride_index_<speed>`` [-] (NaN where the
        variant is unstable at that speed), and ``error`` (the message of a failure, else
        missing). The index is that of ``samples``.

    Raises
    ------
    VehicleError
        An unknown parameter column (with the closest names).
    FileExistsError
        ``out`` holds something else, or this study and ``resume`` is False.
    ValueError
        Bad options, or ``resume`` on a directory of a different study.
    RuntimeError
        A chunk failed :data:`ATTEMPTS` times or the executor broke; the finished chunks are
        kept in ``out``, so the study resumes.

    Examples
    --------
    >>> import railss
    >>> study = railss.parameter_study("seed", {"gamma": [0.04, 0.1]}, workers=1)
    >>> study["critical_speed"].round(1).tolist()
    [61.0, 37.7]
    """
    if _rerun_by_a_worker():  # quietly: the study that started this worker says what to do
        raise SystemExit(RERUN_EXIT)
    if resume and out is None:
        raise ValueError("resume needs the study directory: give out=")
    vehicle = load_vehicle(vehicle)
    samples = _check_samples(samples)
    ride_speeds = tuple(float(v) for v in np.atleast_1d(np.asarray(ride_speeds, dtype=float)))
    if not all(math.isfinite(v) and v > 0 for v in ride_speeds):
        raise ValueError(f"ride speeds must be finite and > 0 [m/s], got {ride_speeds}")
    if len(set(map(_ride_column, ride_speeds))) != len(ride_speeds):
        raise ValueError(f"ride speeds repeat: {ride_speeds}")
    if ride_speeds:
        track = defaults["study.track"] if track is None else track
        track_psd(track)  # an unknown class fails here, not in every variant
        if vehicle.layout != "vehicle":
            raise ValueError(f"the ride index needs a carbody: layout {vehicle.layout!r} has "
                             f"none (give no ride speeds, or use layout 'vehicle')")
    v_min, v_max = _validate.speed_range(
        defaults["critical_speed.v_min"] if v_min is None else v_min,
        defaults["critical_speed.v_max"] if v_max is None else v_max)
    tol = _validate.number(defaults["critical_speed.tol"] if tol is None else tol, "tol", "m/s",
                           positive=True)
    n_grid = _validate.count(defaults["parameter_study.n_grid"] if n_grid is None else n_grid,
                             "n_grid", minimum=2)
    options = dict(v_min=float(v_min), v_max=float(v_max), tol=float(tol), n_grid=n_grid)
    variant_critical_speed(vehicle, options)  # bad options fail here, not in every variant
    workers = _dense.cores() if workers is None else _validate.count(workers, "workers")
    n = len(samples)
    if chunk_size is None:
        chunk_size = min(CHUNK, max(1, -(-n // (4 * _workers_of(executor, workers)))))
    chunk_size = _validate.count(chunk_size, "chunk_size")
    data, columns = vehicle.to_dict(), list(samples.columns)
    manifest = dict(format=FORMAT, vehicle=data, columns=columns, options=options,
                    ride_speeds=list(ride_speeds), track=str(track) if ride_speeds else None,
                    n_variants=n, chunk_size=int(chunk_size))
    store = None if out is None else _Store(out, manifest, samples, resume)
    size = int(chunk_size) if store is None else store.chunk_size

    values = samples.to_numpy()
    results, tasks = {}, {}
    for index, start in enumerate(range(0, n, size)):
        block = values[start:start + size]
        stored = None if store is None else store.load(index, len(block))
        if stored is not None:
            results[index] = stored
        else:
            tasks[index] = (_run_chunk, (data, columns, start, block, options, ride_speeds,
                                         track), len(block))
    resumed = sum(len(r) for r in results.values())

    def done(index, frame):
        if store is not None:
            store.save(index, frame)
        results[index] = frame

    with progress_bar(total=n, initial=resumed, unit="variant", desc="parameter study",
                      progress=progress) as bar:
        if tasks:
            try:
                _execute(tasks, executor, workers, done, bar.update)
            except _ScriptRerun as error:
                if store is not None:
                    store.discard()  # nothing was computed: nothing is left behind
                raise RuntimeError(str(error)) from None
    frame = pd.concat([results[i] for i in sorted(results)])
    frame.index = samples.index
    return ParameterStudy(pd.concat([samples, frame], axis=1), vehicle=vehicle.name,
                          computed=n - resumed, resumed=resumed)
