"""Parameter studies: the critical speed (and ride index) of many vehicle variants.

:func:`parameter_study` evaluates one vehicle variant per row of a design
(:mod:`railss.designs`) in chunks of a few hundred variants, each chunk one task on an
executor: local processes by default, any ``concurrent.futures.Executor``, or a
``dask.distributed.Client``. A variant is evaluated by the same code wherever it runs, with
one BLAS thread, so the results do not depend on the executor. With a study directory every
finished chunk is written as it completes, and a study resumes from what is there
(docs/study.md, "Chunks, executors and resume"). With ``nonlinear=`` every variant also gets
its nonlinear critical speed (:func:`railss.nonlinear_critical_speed`; docs/study.md, "The
nonlinear critical speed of every variant"). The result is a :class:`ParameterStudy`.
Its steps a caller (or a test) may replace: :func:`variant_critical_speed` and
:func:`variant_nonlinear_critical_speed`, the one place each where a study chooses the method,
and :func:`local_pool`, the local executor.
"""

import concurrent.futures as cf
import contextlib
import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import queue
import shutil
import signal
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from . import _dense, _files, _validate
from ._progress import progress_bar
from ._results import ResultTable
from .config import defaults
from .designs import COLUMN_UNITS, WHEEL_RAIL_COLUMNS, factorial_design, parameter_columns
from .model import linear_model, nonlinear_model
from .model.nonlinear_system import nonlinear_model_of
from .nonlinear_settings import wheel_rail_settings
from .response import ride_index
from .stability import critical_speed
from .track import track_psd
from .vehicle import CONTACT_DERIVED, WHEEL_RAIL_KEYS, wheel_rail_value
from .vehicle_file import load_vehicle, vehicle_from_dict

__all__ = ["RESULT_COLUMNS", "NONLINEAR_COLUMNS", "NONLINEAR_STATUSES", "ParameterStudy",
           "parameter_study", "variant_critical_speed", "variant_nonlinear_critical_speed",
           "local_pool", "check_options", "check_nonlinear", "check_study_size",
           "check_study_directory", "study_lock"]

#: The result columns of every variant; ``ride_index_<speed>`` columns follow, then those of
#: :data:`NONLINEAR_COLUMNS` (a nonlinear study), then ``error``.
RESULT_COLUMNS = ("critical_speed", "frequency", "wavelength", "mode", "status")
#: The columns a nonlinear study adds: the speed [m/s], amplitude of ``y_w1`` [m] and
#: frequency [Hz] of the lowest stable cycle, the gap to the linear critical speed [m/s], the
#: Hopf bifurcation's kind and the status (:data:`NONLINEAR_STATUSES`).
NONLINEAR_COLUMNS = ("nonlinear_critical_speed", "nonlinear_amplitude", "nonlinear_frequency",
                     "nonlinear_gap", "hopf", "nonlinear_status")
#: The values of ``nonlinear_status``: ``critical`` (the speed is known) and the outcomes of
#: :func:`railss.nonlinear_critical_speed` without one; ``no linear critical speed`` (the
#: variant's status is not ``critical``: nothing is continued), ``failed`` (the computation
#: raised: the message is in ``error``) and ``invalid`` (invalid parameters).
NONLINEAR_STATUSES = ("critical", "no stable cycle", "no branch found", "still hunting",
                      "no hunting", "no linear critical speed", "failed", "invalid")
#: Most variants in one task: few enough to lose little when a worker dies, enough that the
#: task overhead (milliseconds) is small against the chunk (about 2 s at 9 ms a variant).
CHUNK = 200
#: Most variants in one task of a nonlinear study: each costs seconds, so a few are already
#: far above the task overhead, and small tasks keep both workers busy to the end.
NONLINEAR_CHUNK = 4
#: Times a chunk is tried, and times the local process pool is rebuilt, before a study stops.
ATTEMPTS = 3
#: Format of a study directory: 2 adds the study's identity (``study_id``, a hash of its
#: samples and settings) to ``study.json`` and to every chunk file.
FORMAT = 2
#: The keys of ``study.json``.
MANIFEST_KEYS = ("format", "vehicle", "columns", "options", "ride_speeds", "track",
                 "n_variants", "chunk_size", "study_id")

_TEXT = ("mode", "status", "hopf", "nonlinear_status", "error")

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


def variant_nonlinear_critical_speed(vehicle, linear, options, nonlinear, wheel_rail):
    """The nonlinear critical speed of one variant: the one place a study calls
    :func:`railss.nonlinear_critical_speed`.

    ``linear`` is the variant's :func:`variant_critical_speed` (status ``"critical"``),
    ``nonlinear`` the study's checked settings (:func:`check_nonlinear`), ``wheel_rail`` its
    ``[wheel_rail]`` settings and the variant's own. The continuation runs from the centred
    run's Hopf crossing (the linear critical speed's, with uniform geometry) over the study's
    speed range, up to ``nonlinear["above"]``
    (``railss.defaults["parameter_study.nonlinear_above"]``, 1.05) times the higher of the
    linear critical speed and the centred run's (:func:`railss.hunting.cycles.centre_vehicle`):
    past the fold its stable cycles climb, a fifth of the continuation's cost or more, and a
    lower stable cycle up there is found only if the branch turns back below itself (the
    single call goes on to ``defaults["limit_cycles.range_above"]``, 1.2). The ramp-down keeps
    its own range.
    """
    # numba and the continuation: imported by a nonlinear study's workers only
    from .hunting.critical import nonlinear_critical_speed
    from .hunting.cycles import centre_vehicle

    if nonlinear["method"] == "ramp-down":
        return nonlinear_critical_speed(vehicle, "ramp-down", **wheel_rail)
    top = linear.speed
    centre = centre_vehicle(vehicle, nonlinear_model_of(vehicle, wheel_rail))
    if centre is not vehicle:  # a contact table: its centred run's own critical speed
        centred = critical_speed(centre, v_min=options["v_min"], v_max=options["v_max"])
        if centred.status == "critical":
            top = max(top, centred.speed)
    v_max = min(options["v_max"], nonlinear["above"] * top)
    return nonlinear_critical_speed(vehicle, "continuation", v_min=options["v_min"],
                                    v_max=v_max, branches="critical", **wheel_rail)


def _ride_column(speed):
    return f"ride_index_{speed:g}"


def _columns(ride_speeds, nonlinear=None):
    return [*RESULT_COLUMNS, *map(_ride_column, ride_speeds),
            *(NONLINEAR_COLUMNS if nonlinear else ()), "error"]


def _blank(ride_speeds, nonlinear):
    """The row of a variant before anything is known: NaN numbers, status ``invalid``."""
    row = dict.fromkeys(_columns(ride_speeds, nonlinear), math.nan)
    row.update(mode=None, status="invalid", error=None)
    if nonlinear:
        row.update(hopf=None, nonlinear_status="invalid")
    return row


def _evaluate(vehicle, changes, options, ride_speeds, track, nonlinear=None):
    """The results of one variant as a dict; an error goes into its row, never raised.

    ``changes`` are the variant's design values, the vehicle's parameters and (a nonlinear
    study) its own ``[wheel_rail]`` settings; ``nonlinear`` is None or the checked
    ``{"method": ..., "wheel_rail": {...}}`` of :func:`check_nonlinear`.
    """
    row = _blank(ride_speeds, nonlinear)
    settings = {key: changes.pop(key) for key in WHEEL_RAIL_COLUMNS if key in changes}
    try:
        variant = vehicle.replace(**changes)
        for key, value in settings.items():  # the file's check: friction in (0, 1], ...
            settings[key] = wheel_rail_value(key, value)
        result = variant_critical_speed(variant, options)
    except (ValueError, ArithmeticError) as error:  # VehicleError is a ValueError
        row["error"] = str(error)
        return row
    row.update(result.to_row())
    errors = []
    for speed in ride_speeds:
        # No stationary response where the variant is unstable: NaN, not an error.
        if any(start <= speed <= end for start, end in result.intervals):
            continue
        try:
            row[_ride_column(speed)] = ride_index(variant, speed, track)
        except (ValueError, ArithmeticError) as error:
            errors[:] = errors or [f"ride index at {speed:g} m/s: {error}"]  # the first says it
    if nonlinear:
        cells, error = _nonlinear_row(variant, result, options, nonlinear, settings)
        row.update(cells)
        errors += [error] if error else []
    row["error"] = "; ".join(errors) or None
    return row


def _nonlinear_row(variant, linear, options, nonlinear, settings):
    """The nonlinear columns of one variant and the message of a failure (else None)."""
    empty = dict.fromkeys(NONLINEAR_COLUMNS[:4], math.nan)
    if linear.status != "critical":  # no Hopf crossing to start from: nothing continued
        return {**empty, "hopf": None, "nonlinear_status": "no linear critical speed"}, None
    try:
        result = variant_nonlinear_critical_speed(variant, linear, options, nonlinear,
                                                  {**nonlinear["wheel_rail"], **settings})
        status = result.status
        if status not in NONLINEAR_STATUSES[:5]:
            raise ValueError(f"unknown status {status!r}")
        speed = math.nan if result.speed is None else float(result.speed)
        # a speed is there with status "critical" only, and then a finite positive one
        if not (math.isfinite(speed) and speed > 0 if status == "critical"
                else math.isnan(speed)):
            raise ValueError(f"status {status!r} with speed {result.speed!r}")
    # Anything the continuation or the ramp raises is this variant's failure, not the
    # study's: said in its row, its speed NaN (KeyboardInterrupt and MemoryError stop it).
    except (ValueError, ArithmeticError, RuntimeError, LookupError, TypeError) as error:
        kind = "" if isinstance(error, ValueError) else f"{type(error).__name__}: "
        return ({**empty, "hopf": None, "nonlinear_status": "failed"},
                f"nonlinear critical speed: {kind}{error}")

    def number(value):
        return math.nan if value is None or status != "critical" else float(value)

    return {"nonlinear_critical_speed": speed, "nonlinear_amplitude": number(result.amplitude),
            "nonlinear_frequency": number(result.frequency), "nonlinear_gap": number(result.gap),
            "hopf": result.hopf, "nonlinear_status": status}, None


def _run_chunk(vehicle, columns, start, values, options, ride_speeds, track, nonlinear=None):
    """Evaluate rows ``start, start + 1, ...`` of a design: one task (runs in a worker).

    ``vehicle`` is the dict of :meth:`Vehicle.to_dict` (a Vehicle's notes do not pickle).
    One BLAS thread, wherever this runs: the same arithmetic on every executor.
    """
    vehicle = vehicle_from_dict(vehicle)
    names = parameter_columns(columns, wheel_rail=bool(nonlinear))
    with _dense.single_threaded_blas():
        rows = [_evaluate(vehicle, {n: float(x) for c, x in zip(columns, row) for n in names[c]},
                          options, ride_speeds, track, nonlinear) for row in values]
    frame = pd.DataFrame(rows, columns=_columns(ride_speeds, nonlinear),
                         index=pd.RangeIndex(start, start + len(rows)))
    return _typed(frame)


def _typed(frame):
    """Floats as float64, text as pandas' ``string`` (missing: NA), whatever the source."""
    return frame.astype({c: (pd.StringDtype() if c in _TEXT else "float64")
                         for c in frame.columns})


@contextlib.contextmanager
def _interrupt_blocked():
    """SIGINT blocked in this thread for the block: a worker process started inside inherits
    the mask, so the Ctrl-C that a terminal sends to the whole process group cannot stop it
    with a traceback of its own while it starts (its initializer then ignores SIGINT). A
    Ctrl-C meanwhile still reaches the study: another thread takes it, or it waits until the
    block ends. (multiprocessing starts its resource tracker the same way.)"""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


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
def _busy(path, pid):
    return BlockingIOError(f"another railss study is writing {path} (pid {pid}): wait for it "
                           f"to finish, or choose another directory")


def _holder(lock):
    """The process id written in a lock file held by another process ("unknown" if it has
    not written it yet: it does so right after taking the lock)."""
    for _ in range(50):
        with contextlib.suppress(OSError, ValueError):
            return int(lock.read_text(encoding="ascii").strip())
        time.sleep(0.01)
    return "unknown"


def _acquire(path):
    """Take the lock file of the study directory ``path``: an open descriptor, or
    BlockingIOError naming the process that holds it."""
    lock = path / _files.LOCK
    for _ in range(20):
        if _files.fcntl is None:  # pragma: no cover - not POSIX: the file, its pid, staleness
            try:
                fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                pid = _holder(lock)
                if pid == "unknown" or _files._pid_alive(pid):
                    raise _busy(path, pid) from None
                lock.unlink(missing_ok=True)  # its writer died: stale
                continue
        else:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                _files.fcntl.flock(fd, _files.fcntl.LOCK_EX | _files.fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise _busy(path, _holder(lock)) from None
            try:  # the holder before us may have removed the file as we opened it
                current = os.stat(lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                current = False
            if not current:
                os.close(fd)
                continue
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        return fd
    raise _busy(path, "unknown")  # pragma: no cover - 20 removals in a row


#: The study directories this process holds: ``{real path: [thread id, depth]}`` (a study
#: file's run holds its directory and calls parameter_study, which takes it again).
_HELD = {}
_HELD_GUARD = threading.Lock()


@contextlib.contextmanager
def study_lock(path):
    """Hold the study directory ``path`` (made if missing) for the ``with`` block.

    Two writers of one directory would mix their chunks: the second is refused at once with
    BlockingIOError ("another railss study is writing ``path`` (pid N)"). The lock is a file
    ``.railss-lock`` in the directory, locked (``flock``) while held, so the lock of a
    process that died is free again; it is removed when released, and a directory this
    made is removed too if nothing else is in it. The same thread may take it again inside
    the block (a study file's run holds it across :func:`parameter_study`).
    """
    path = Path(path)
    key, me = os.path.realpath(path), threading.get_ident()
    with _HELD_GUARD:
        held = _HELD.get(key)
        if held is not None and held[0] != me:
            raise _busy(path, os.getpid())
        if held is not None:
            held[1] += 1
    if held is not None:
        try:
            yield path
        finally:
            with _HELD_GUARD:
                held[1] -= 1
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        path.mkdir()
        made = True
    except FileExistsError:
        if not path.is_dir():
            raise FileExistsError(f"{path} is a file, not a study directory: choose a "
                                  f"directory") from None
        made = False
    try:
        fd = _acquire(path)
    except BaseException:
        if made:
            with contextlib.suppress(OSError):
                path.rmdir()
        raise
    with _HELD_GUARD:
        _HELD[key] = [me, 1]
    try:
        yield path
    finally:
        with _HELD_GUARD:
            del _HELD[key]
        (path / _files.LOCK).unlink(missing_ok=True)  # while still holding it
        os.close(fd)
        if made:
            with contextlib.suppress(OSError):
                path.rmdir()  # only if empty: nothing was written in it


_ADVICE = "it is no study this railss can resume: choose another directory"


def _load_manifest(path):
    """The JSON object of ``path/study.json``, or ValueError naming the file and what is
    wrong (not text, not JSON, not an object)."""
    manifest = path / "study.json"
    try:
        data = json.loads(manifest.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"{manifest}: not a railss study manifest (not UTF-8 text); "
                         f"{_ADVICE}") from None
    except ValueError as error:
        raise ValueError(f"{manifest}: not a railss study manifest (not valid JSON: {error}); "
                         f"{_ADVICE}") from None
    if not isinstance(data, dict):
        kind = {list: "an array", str: "a string", bool: "a boolean", type(None): "null"}.get(
            type(data), "a number")
        raise ValueError(f"{manifest}: not a railss study manifest (JSON {kind}, not an object "
                         f"of {', '.join(MANIFEST_KEYS)}); {_ADVICE}")
    return data


def _read_manifest(path):
    """The checked ``study.json`` of the study directory ``path``, or ValueError naming the
    file and what is wrong with it."""
    manifest = path / "study.json"
    data = _load_manifest(path)
    if "format" in data and data["format"] != FORMAT:
        raise ValueError(f"{manifest}: a study of format {_validate.show(data.get('format'))}; "
                         f"this railss resumes format {FORMAT} only: start the study in "
                         f"another directory")
    missing = [k for k in MANIFEST_KEYS if k not in data]
    if missing:
        raise ValueError(f"{manifest}: not a railss study manifest (no {', '.join(missing)}); "
                         f"{_ADVICE}")
    for key in ("n_variants", "chunk_size"):
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{manifest}: {key} must be an integer >= 1, got "
                             f"{_validate.show(value)}; {_ADVICE}")
    return data


def _rows_done(path):
    """Variants in the readable chunk files of the study directory ``path``."""
    import pyarrow.parquet as pq

    done = 0
    for chunk in (path / "chunks").glob("chunk-*.parquet"):
        with contextlib.suppress(OSError, ValueError):
            done += pq.ParquetFile(chunk).metadata.num_rows
    return done


def _foreign(path):
    """Whether ``path`` holds entries but no study (the lock file of a study aside)."""
    return path.is_dir() and any(entry.name != _files.LOCK for entry in path.iterdir())


def check_study_directory(out, resume=False, how="give resume=True"):
    """Check, before any computing, that ``out`` can take a study: returns its manifest
    (``study.json``, when ``resume`` continues it) or None (a new or empty directory).

    Refused: a directory holding a study when ``resume`` is False (``how`` says how to
    continue it, e.g. "run the same command with --resume"), one holding anything else, a
    file, an unreadable ``study.json`` or a missing ``samples.parquet`` (each message names
    the file and what is wrong).
    """
    path = Path(out)
    if not os.fspath(out):
        raise ValueError("out: '' names no study directory; give a directory name")
    if path.exists() and not path.is_dir():
        raise FileExistsError(f"{path} is a file, not a study directory: choose a directory")
    lock = path / _files.LOCK
    if os.path.realpath(path) not in _HELD and _files._locked(lock):
        raise _busy(path, _holder(lock))  # its files are half written: say who writes them
    manifest = path / "study.json"
    if not (manifest.exists() or manifest.is_symlink()):
        if _foreign(path):
            raise FileExistsError(f"{path} is not empty and holds no parameter study: nothing "
                                  f"is written over it; choose another directory")
        return None
    if not resume:
        try:
            total = _load_manifest(path).get("n_variants")
        except (OSError, ValueError) as error:
            raise FileExistsError(f"{path} holds a study.json, so nothing is written over it: "
                                  f"{error}") from None
        raise FileExistsError(
            f"{path} holds a parameter study already ({_rows_done(path)} of "
            f"{'?' if total is None else _validate.show(total)} variants "
            f"done): to continue it, {how}; or choose another directory")
    stored = _read_manifest(path)
    if not (path / "samples.parquet").is_file():
        raise ValueError(f"{path / 'samples.parquet'} is missing: the study in {path} cannot "
                         f"be resumed without its samples; start it in another directory")
    return stored


def _study_id(manifest, samples):
    """What identifies a study's results: a hash of its settings and of its samples (values
    and index), stored in ``study.json`` and in every chunk file."""
    digest = hashlib.sha256(json.dumps({k: v for k, v in manifest.items()
                                        if k not in ("chunk_size", "study_id")},
                                       sort_keys=True).encode("utf-8"))
    digest.update(np.ascontiguousarray(samples.to_numpy(dtype="float64")).tobytes())
    index = samples.index
    digest.update(repr(index).encode("utf-8") if isinstance(index, pd.RangeIndex)
                  else "\0".join(map(repr, index)).encode("utf-8"))
    return digest.hexdigest()


class _Store:
    """A study directory: ``study.json`` (what is computed), ``samples.parquet`` and one
    ``chunks/chunk-NNNNNN.parquet`` per finished chunk, each written atomically, each chunk
    stamped with the study's identity and its rows. Made under :func:`study_lock`."""

    def __init__(self, path, manifest, samples, resume):
        self.path = Path(path)
        self.chunks = self.path / "chunks"
        self.study_id = manifest["study_id"]
        self.fresh = self.saved = False
        stored = check_study_directory(self.path, resume)
        if stored is not None:
            self._check(stored, manifest, samples)
            self.chunk_size = stored["chunk_size"]
            _files.clean_stale(self.chunks / "*")  # from a process killed mid-write
            return
        self.fresh = True
        self.chunks.mkdir(parents=True, exist_ok=True)
        self.chunk_size = manifest["chunk_size"]
        _files.write_with(self.path / "samples.parquet", samples.to_parquet)
        _files.write_text(self.path / "study.json", json.dumps(manifest, indent=1))

    def _check(self, stored, manifest, samples):
        fresh = json.loads(json.dumps(manifest))
        # both ways: "nonlinear" is only in the manifest of a nonlinear study
        changed = [k for k in {**stored, **fresh} if k not in ("chunk_size", "study_id")
                   and stored.get(k) != fresh.get(k)]
        if changed:
            raise ValueError(f"{self.path} holds a different study (its {', '.join(changed)} "
                             f"differ): resume it with the same vehicle, design and options, "
                             f"or choose another directory")
        try:
            before = pd.read_parquet(self.path / "samples.parquet")
        except (OSError, ValueError) as error:
            raise ValueError(f"{self.path / 'samples.parquet'}: unreadable ({error}); the "
                             f"study cannot be resumed: start it in another directory") from None
        if not (list(before.columns) == list(samples.columns) and before.index.equals(
                samples.index) and np.array_equal(before.to_numpy(), samples.to_numpy(),
                                                  equal_nan=True)):
            raise ValueError(f"{self.path} holds a study of different samples: resume it with "
                             f"the same design (the same seed), or choose another directory")
        if stored["study_id"] != self.study_id:
            raise ValueError(f"{self.path / 'study.json'}: its study_id is not that of its "
                             f"samples and settings (the file was edited or copied): start "
                             f"the study in another directory")

    def _file(self, index):
        return self.chunks / f"chunk-{index:06d}.parquet"

    def load(self, index, start, rows):
        """The stored results of chunk ``index`` (rows ``start`` on, ``rows`` of them) if
        complete, else None; a chunk of another study is refused (ValueError)."""
        import pyarrow.parquet as pq

        path = self._file(index)
        if not path.is_file():
            return None
        try:
            table = pq.read_table(path)
            stamp = json.loads((table.schema.metadata or {}).get(b"railss", b"null"))
        except (OSError, ValueError):  # unreadable: computed again and written over
            return None
        if stamp != {"study_id": self.study_id, "start": start, "rows": rows}:
            raise ValueError(f"{path} holds results of another study than {self.path} (other "
                             f"samples or settings, or other rows: written by another "
                             f"process or copied in): nothing is read from it; remove it to "
                             f"compute its chunk again, or start the study in another "
                             f"directory")
        return _typed(table.to_pandas())

    def save(self, index, frame):
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(frame)
        stamp = json.dumps({"study_id": self.study_id, "start": int(frame.index[0]),
                            "rows": len(frame)}).encode("utf-8")
        table = table.replace_schema_metadata({**(table.schema.metadata or {}),
                                               b"railss": stamp})
        _files.write_with(self._file(index), lambda p: pq.write_table(table, p))
        self.saved = True

    def discard(self):
        """Remove what this call wrote in a new study directory (:func:`study_lock` then
        removes the directory if it made it)."""
        if not self.fresh:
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

    Each future puts itself on a queue when it ends, and this waits on the queue alone: a
    Ctrl-C then lands outside the futures' locks (``concurrent.futures.wait`` takes the lock
    of every pending future in a Python loop, and one left taken by the interrupt hangs the
    pool's thread for good).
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
    ended = queue.SimpleQueue()

    def submit(index):
        function, args, _ = tasks[index]
        attempts[index] += 1
        try:
            with _interrupt_blocked() if own else contextlib.nullcontext():
                future = pool.submit(function, *args)  # starts a worker, the first times
        except RuntimeError as error:  # e.g. "cannot schedule new futures after shutdown"
            if own:
                raise
            raise ValueError(f"executor: the {type(executor).__name__} takes no tasks: "
                             f"{error}") from None
        pending[future] = index
        future.add_done_callback(ended.put)
        processes.update(getattr(pool, "_processes", None) or {})  # no public API

    try:
        for index in tasks:
            submit(index)
        while pending:
            future = ended.get()
            index = pending.pop(future, None)
            if index is None:  # of a pool given up: its chunk was submitted again
                continue
            try:
                result = future.result()
            except cf.BrokenExecutor:  # a worker died: not necessarily this chunk's fault
                if _rerun_exit(processes.values()):
                    raise _ScriptRerun(RERUN_MESSAGE) from None
                if not own or rebuilds >= ATTEMPTS:
                    raise RuntimeError("the executor broke (a worker died); the finished chunks "
                                       "are kept: resume the study") from None
                rebuilds += 1
                _stop(pool)
                pool = local_pool(workers)
                processes.clear()
                again = sorted([index, *pending.values()])
                pending.clear()
                for index in again:
                    attempts[index] -= 1  # a rebuild is not counted against the chunk
                    submit(index)
                continue
            except Exception as error:
                if attempts[index] >= ATTEMPTS:
                    raise RuntimeError(f"chunk {index} failed {attempts[index]} times; the "
                                       f"finished chunks are kept: {error}") from error
                submit(index)
                continue
            done(index, result)
            progress(tasks[index][2])
    except BaseException:
        if own:
            _stop(pool)  # cancels what has not started: no future is cancelled twice
        else:
            for future in pending:
                future.cancel()
        raise
    if own:
        pool.shutdown()


def _stop(pool):
    """Stop a local pool now, its running chunks too (Ctrl-C should not wait for them).

    Only the pool's own thread cancels its futures (``cancel_futures``): a future cancelled
    from here as well could be one it then marks broken when its worker is terminated, and
    it would die on ``InvalidStateError: CANCELLED`` with a traceback after the study's own
    message. The thread is waited for, so nothing of the pool prints after this returns.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values())  # no public API
    thread = getattr(pool, "_executor_manager_thread", None)  # nor here
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    # the terminated workers end the thread at once; a second Ctrl-C does not cut this short
    deadline = time.monotonic() + 10.0
    while thread is not None and thread.is_alive() and time.monotonic() < deadline:
        with contextlib.suppress(KeyboardInterrupt):
            thread.join(0.05)


def _check_samples(samples, wheel_rail=False):
    if isinstance(samples, pd.DataFrame):
        frame = samples.copy()
    elif isinstance(samples, Mapping):
        frame = factorial_design(samples)
    else:
        raise TypeError(f"samples must be a DataFrame (one row per variant) or a mapping of "
                        f"values (a full-factorial grid), got {type(samples).__name__}")
    frame.columns = [str(c) for c in frame.columns]
    names = parameter_columns(frame.columns, wheel_rail=wheel_rail)
    if not len(frame):
        raise ValueError("samples has no rows: nothing to study")
    for column in frame.columns:
        frame[column] = _column(frame[column], column, COLUMN_UNITS[names[column][0]])
    return frame


def _column(series, column, unit):
    """A design column as floats: real numbers, or NaN (that variant is invalid, its row
    says so); a bool or a string (even "0.1") is refused, naming the column and the row."""
    extension = isinstance(series.dtype, pd.api.extensions.ExtensionDtype)
    if extension and pd.api.types.is_numeric_dtype(series.dtype) and not (
            pd.api.types.is_bool_dtype(series.dtype)):
        values = series.to_numpy("float64", na_value=np.nan)  # pandas' Int64, Float64
    else:
        values = series.to_numpy()
    name = f"samples column {column!r}"
    try:
        return _validate.array(values, name, unit, finite=False)
    except ValueError:
        for label, item in zip(series.index, values):  # the first value that is no number
            try:
                _validate.number(item, name, unit, finite=False)
            except ValueError:
                raise ValueError(f"{name} must hold real numbers [{unit}], got "
                                 f"{_validate.show(item)} in row {label!r}") from None
        raise


def check_options(vehicle, *, v_min=None, v_max=None, tol=None, n_grid=None, ride_speeds=(),
                  track=None, name=str):
    """The checked settings of a study: ``(options, ride_speeds, track)``.

    ``options`` are those of :func:`variant_critical_speed` (``v_min``, ``v_max``, ``tol``,
    ``n_grid``, defaults filled in as :func:`parameter_study` documents), ``ride_speeds`` a
    tuple of speeds inside :data:`railss._validate.SPEED_RANGE` (the ride index's), ``track``
    the class of the ride index (None without ride speeds). ``name(key)`` is how a message
    names a setting (a study file names its file and table). Nothing is computed.
    """
    v_min = _validate.speed(defaults["critical_speed.v_min"] if v_min is None else v_min,
                            name("v_min"))
    v_max = _validate.speed(defaults["critical_speed.v_max"] if v_max is None else v_max,
                            name("v_max"))
    if not v_min < v_max:
        raise ValueError(f"need {name('v_min')} < v_max [m/s], got v_min={v_min:g}, "
                         f"v_max={v_max:g}")
    tol = _validate.number(defaults["critical_speed.tol"] if tol is None else tol, name("tol"),
                           "m/s", positive=True)
    n_grid = _validate.count(defaults["parameter_study.n_grid"] if n_grid is None else n_grid,
                             name("n_grid"), minimum=2)
    try:
        empty = len(ride_speeds) == 0
    except TypeError:  # one speed
        empty = False
    # the ride index's own range, refused here rather than in every row
    speeds = () if empty else tuple(
        float(v) for v in _validate.speeds(ride_speeds, name("ride_speeds")).ravel())
    if len(set(map(_ride_column, speeds))) != len(speeds):
        raise ValueError(f"{name('ride_speeds')} repeat: {', '.join(f'{v:g}' for v in speeds)}"
                         f" [m/s]")
    if speeds:
        track = defaults["study.track"] if track is None else track
        try:
            track_psd(track)  # an unknown class fails here, not in every variant
        except ValueError as error:
            raise ValueError(f"{name('track')}: {error}") from None
        if vehicle.layout != "vehicle":
            raise ValueError(f"{name('ride_speeds')}: the ride index needs a carbody: layout "
                             f"{vehicle.layout!r} has none (give no ride speeds, or use layout "
                             f"'vehicle')")
    else:
        track = None
    options = dict(v_min=float(v_min), v_max=float(v_max), tol=float(tol), n_grid=n_grid)
    return options, speeds, track


def _nonlinear_method(nonlinear, name):
    """``nonlinear=`` as a method name, or None (no nonlinear critical speed)."""
    if nonlinear is None or (isinstance(nonlinear, (bool, np.bool_)) and not nonlinear):
        return None
    from .hunting.critical import METHODS as NONLINEAR_METHODS  # numba, for nonlinear only

    if isinstance(nonlinear, (bool, np.bool_)):
        return NONLINEAR_METHODS[0]  # True: the continuation, the one that finds the fold
    if isinstance(nonlinear, str) and nonlinear in NONLINEAR_METHODS:
        return nonlinear
    raise ValueError(f"{name('nonlinear')} must be True, False or a method "
                     f"({', '.join(map(repr, NONLINEAR_METHODS))}), got "
                     f"{_validate.show(nonlinear)}"
                     + (_validate.suggest(nonlinear, NONLINEAR_METHODS)
                        if isinstance(nonlinear, str) else ""))


def check_nonlinear(vehicle, nonlinear=False, wheel_rail=None, columns=(), name=str,
                    folder=None):
    """The checked nonlinear settings of a study: None (none asked for) or
    ``{"method": ..., "wheel_rail": {...}}``, JSON-ready.

    ``nonlinear`` is False (or None), True (``"continuation"``) or a method of
    :func:`railss.nonlinear_critical_speed`; ``wheel_rail`` a mapping of
    :data:`railss.vehicle.WHEEL_RAIL_KEYS` over the vehicle's ``[wheel_rail]`` table, each
    value checked as the file's (:func:`railss.vehicle.wheel_rail_value`), a geometry file
    made absolute (relative to ``folder``, default the working directory) and read.
    ``columns`` are the design's: a ``[wheel_rail]`` setting there is each variant's own, and
    none may be given twice. The settings the nonlinear forces need (friction unless the
    creep law is linear, the flange's clearance and stiffness) must come from one of the three.
    ``name(key)`` names a setting in a message. The continuation's ``"above"`` is
    ``railss.defaults["parameter_study.nonlinear_above"]``, read here (the workers may be other
    processes). Nothing is computed.
    """
    method = _nonlinear_method(nonlinear, name)
    if wheel_rail is None:
        wheel_rail = {}
    if not isinstance(wheel_rail, Mapping):
        raise ValueError(f"{name('wheel_rail')} must be a mapping of [wheel_rail] settings "
                         f"({', '.join(WHEEL_RAIL_KEYS)}), got {_validate.show(wheel_rail)}")
    if method is None:
        if wheel_rail:
            raise ValueError(f"{name('wheel_rail')} is for the nonlinear critical speed: give "
                             f"{name('nonlinear')} too (True or a method), or no "
                             f"{name('wheel_rail')}")
        return None
    checked = {}
    for key, value in wheel_rail.items():
        if key not in WHEEL_RAIL_KEYS:
            raise ValueError(f"{name('wheel_rail')}: unknown setting {_validate.show(key)}"
                             + _validate.suggest(str(key), WHEEL_RAIL_KEYS)
                             + f" (settings: {', '.join(WHEEL_RAIL_KEYS)})")
        if key in columns:
            raise ValueError(f"{name('wheel_rail')}: {key} is a design column too: give it "
                             f"once (the column varies it, {name('wheel_rail')} fixes it)")
        if key == "geometry" and isinstance(value, os.PathLike):
            value = os.fspath(value)
        try:
            value = wheel_rail_value(key, value)
        except ValueError as error:
            raise ValueError(f"{name('wheel_rail')} {key}: {error}") from None
        if key == "geometry" and value not in ("uniform", "pair"):
            # a table file: found from any working directory, the workers' too
            value = os.path.abspath(os.path.join(folder or os.curdir,
                                                 os.path.expanduser(value)))
        checked[key] = value
    try:
        settings = wheel_rail_settings(vehicle, **checked)
    except ValueError as error:
        raise ValueError(f"{name('wheel_rail')}: {error}") from None
    # a variant that changes a key the pair derives has no pair (Vehicle.replace), so no
    # tables of it: refused here rather than failing in every such variant
    derived = [c for c in columns
               for n in str(c).split("=") if n in (*CONTACT_DERIVED, "Q", "r0")]
    if checked.get("geometry") == "pair" and derived:
        raise ValueError(f"{name('wheel_rail')} geometry 'pair': design column {derived[0]!r} "
                         f"changes what the wheel/rail pair derives, and a variant that changes "
                         f"it has no pair: give 'uniform' or a contact table file")
    varied = [column for column in columns if column in WHEEL_RAIL_COLUMNS]
    needed = ["flange_clearance", "flange_stiffness"]
    needed += [] if settings.creep_law == "linear" else ["friction"]
    missing = [key for key in needed if getattr(settings, key) is None and key not in varied]
    if missing:
        raise ValueError(f"the nonlinear critical speed needs {', '.join(missing)}: give "
                         f"{'it' if len(missing) == 1 else 'each'} in {name('wheel_rail')}, as "
                         f"a design column, or in the vehicle file's [wheel_rail] table")
    if all(getattr(settings, key) is not None for key in needed):
        # what no check foresaw (a table that does not fit) fails here, not in every variant
        table = None if isinstance(settings.geometry, str) else settings.geometry
        try:
            nonlinear_model(vehicle, creep_law=settings.creep_law, friction=settings.friction,
                            flange_clearance=settings.flange_clearance,
                            flange_stiffness=settings.flange_stiffness, table=table)
        except ValueError as error:
            raise ValueError(f"{name('wheel_rail')}: {error}") from None
    if method == "ramp-down":  # the ramp keeps its own range
        return {"method": method, "wheel_rail": checked}
    key = "parameter_study.nonlinear_above"
    above = _validate.number(defaults[key], f'defaults["{key}"]', "-", positive=True)
    if not above > 1:
        raise ValueError(f'defaults["{key}"] must be above 1 (the continuation starts at the '
                         f'linear critical speed), got {_validate.show(above)}')
    return {"method": method, "wheel_rail": checked, "above": above}


def check_study_size(vehicle, n_variants, n_parameters, options, ride_speeds,
                     what="the study", hint="fewer variants (or the study in parts)", name=str,
                     nonlinear=None):
    """Refuse, before anything is computed, a study whose table or whose critical-speed grid
    of one variant would pass the memory limit (:func:`railss._validate.check_size`).

    The grid of ``options["n_grid"]`` speeds takes the state matrices ``A(v)`` at every speed
    at once (as :meth:`railss.model.LinearModel.state_matrix` counts them); the table takes
    each variant's samples and numbers twice (the chunks, then the merged table) and its
    three text columns. ``hint`` says how to have fewer variants, ``name(key)`` names
    ``n_grid`` (as in :func:`check_options`).
    """
    a0 = linear_model(vehicle).state_matrices[0]
    _validate.check_size(f"the critical-speed grid of each variant of {what}",
                         options["n_grid"], 3 * a0.nbytes + 8, hint=f"a smaller {name('n_grid')}",
                         items="grid speeds")
    extra = (len(NONLINEAR_COLUMNS), 2) if nonlinear else (0, 0)  # numbers, text columns
    per_variant = (2 * 8 * (n_parameters + len(RESULT_COLUMNS) + len(ride_speeds) + extra[0])
                   + (3 + extra[1]) * 64)
    _validate.check_size(f"the table of {what}", n_variants, per_variant, hint=hint,
                         items="variants")


def _check_executor(executor):
    """Refuse an executor that cannot take tasks before anything is written."""
    if executor is None:
        return
    if _is_dask_client(executor):
        status = str(getattr(executor, "status", "running"))
        if status != "running":
            raise ValueError(f"executor: the dask Client is {status}, not running: connect a "
                             f"new Client (or give none: local processes)")
    elif not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor must be a concurrent.futures.Executor or a "
                        f"dask.distributed.Client, got {type(executor).__name__}")


def parameter_study(vehicle, samples, executor=None, *, workers=None, chunk_size=None,
                    out=None, resume=False, ride_speeds=(), track=None, v_min=None,
                    v_max=None, tol=None, n_grid=None, nonlinear=False, wheel_rail=None,
                    progress=False):
    """The critical speed (and ride index, and nonlinear critical speed) of every vehicle
    variant of a design.

    Each row of ``samples`` is a variant: the vehicle with that row's parameter values. Its
    critical speed is :func:`railss.critical_speed`'s, its ride index
    :func:`railss.ride_index`'s and its nonlinear critical speed
    :func:`railss.nonlinear_critical_speed`'s, evaluated in chunks of variants on ``executor``
    (docs/study.md; docs/stability.md, "Critical speed", for the critical speed;
    docs/limit_cycles.md for the nonlinear one).

    Parameters
    ----------
    vehicle : Vehicle or str
        The base vehicle: a Vehicle, a preset name or a TOML file path.
    samples : pandas.DataFrame or mapping
        One row per variant, one column per numeric parameter in its unit
        (:data:`railss.vehicle.PARAMETER_UNITS`; ``"k_px=k_py"`` sets both), e.g. from
        :func:`railss.sample_design`; a mapping ``{parameter: values}`` is the full-factorial
        grid of :func:`railss.factorial_design`. A nonlinear study may also vary
        ``friction`` [-], ``flange_clearance`` [m] and ``flange_stiffness`` [N/m]
        (:data:`railss.designs.WHEEL_RAIL_COLUMNS`), each a column of its own.
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where the chunks run. Default: ``workers`` local processes (spawned, one BLAS thread
        each; a script keeps its code under ``if __name__ == "__main__":``). A dask Client
        re-runs the chunks of a worker that dies; a process pool of railss's own is rebuilt
        when one of its workers dies.
    workers : int, optional
        Number of local processes when ``executor`` is None (default: the usable cores).
    chunk_size : int, optional
        Variants per task (default: :data:`CHUNK`, :data:`NONLINEAR_CHUNK` in a nonlinear
        study, fewer for small studies so that every worker has chunks). A resumed study
        keeps the chunk size it was started with.
    out : path-like, optional
        Study directory: every finished chunk is written there as it completes, stamped with
        the study's identity (a hash of its samples and settings, also in ``study.json``).
        It must be new or empty, or hold this same study and ``resume`` be True; one study
        writes it at a time (:func:`study_lock`).
    resume : bool
        Continue the study in ``out``: only the chunks not there are computed.
    ride_speeds : sequence of float
        Speeds of Sperling's ride index [m/s], each inside
        :data:`railss._validate.SPEED_RANGE` as :func:`railss.ride_index` takes them
        (default: none; each costs about ten critical speeds).
    track : str, optional
        Track PSD class of the ride index (:func:`railss.track_psd`; default
        ``railss.defaults["study.track"]``, "fra5").
    v_min, v_max, tol, n_grid
        Of :func:`railss.critical_speed`'s grid method: speed range [m/s], tolerance [m/s],
        grid size (defaults ``railss.defaults["critical_speed.v_min"]``, ``[".v_max"]``,
        ``[".tol"]`` and ``["parameter_study.n_grid"]``, 24 speeds: a step of 6.5 m/s over
        1-150 m/s, finer than the single call's, since no one looks at each variant). The
        continuation of a nonlinear study runs over ``v_min`` to the lower of ``v_max`` and
        1.2 times the variant's linear critical speed.
    nonlinear : bool or str
        Also the nonlinear critical speed of every variant (seconds each, where the linear
        one takes milliseconds): False (default), True or ``"continuation"`` (the fold of the
        branch of limit cycles), or ``"ramp-down"`` (:func:`railss.nonlinear_critical_speed`).
        Only variants with a linear critical speed are continued.
    wheel_rail : mapping, optional
        The nonlinear forces' settings over the vehicle file's ``[wheel_rail]`` table:
        ``friction``, ``creep_law``, ``geometry`` (a table file: read by the workers, so a
        cluster's workers need the same path), ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]; a design column of the same name varies it per variant.    progress : bool or None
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
        variant is unstable at that speed), with ``nonlinear`` the :data:`NONLINEAR_COLUMNS`:
        ``nonlinear_critical_speed`` [m/s], ``nonlinear_amplitude`` [m] (of ``y_w1``) and
        ``nonlinear_frequency`` [Hz] of the lowest stable cycle (continuation; NaN by ramp-down),
        ``nonlinear_gap`` [m/s] (the linear critical speed less the nonlinear one, each NaN
        unless ``nonlinear_status`` is ``"critical"``), ``hopf`` (``"subcritical"``,
        ``"supercritical"`` or missing) and ``nonlinear_status`` (:data:`NONLINEAR_STATUSES`),
        and ``error`` (the message of a failure, else missing). The index is that of
        ``samples``.

    Raises
    ------
    VehicleError
        An unknown parameter column (with the closest names).
    FileExistsError
        ``out`` holds something else, or this study and ``resume`` is False.
    BlockingIOError
        Another study is writing ``out`` now (the message names its process).
    ValueError
        Bad options (``nonlinear``, ``wheel_rail`` and the settings the nonlinear forces need
        too), a bool or a string in ``samples``, a study too large for the memory
        limit, a closed executor (all before anything is computed); ``resume`` on a
        directory of a different study, or one whose ``study.json``, ``samples.parquet`` or
        chunks are not this study's (the message names the file).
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
    # every argument checked before anything is computed or written (issue 17 item 13)
    if not isinstance(resume, (bool, np.bool_)):
        raise ValueError(f"resume must be True or False, got {_validate.show(resume)}")
    if resume and out is None:
        raise ValueError("resume needs the study directory: give out=")
    if out is not None and not os.fspath(out):
        raise ValueError("out: '' names no study directory; give a directory name")
    vehicle = load_vehicle(vehicle)
    method = _nonlinear_method(nonlinear, str)  # which columns a design may have
    samples = _check_samples(samples, wheel_rail=method is not None)
    options, ride_speeds, track = check_options(vehicle, v_min=v_min, v_max=v_max, tol=tol,
                                                n_grid=n_grid, ride_speeds=ride_speeds,
                                                track=track)
    nonlinear = check_nonlinear(vehicle, nonlinear, wheel_rail, list(samples.columns))
    check_study_size(vehicle, len(samples), samples.shape[1], options, ride_speeds,
                     nonlinear=nonlinear)
    _check_executor(executor)
    workers = _dense.cores() if workers is None else _validate.count(workers, "workers")
    n = len(samples)
    if chunk_size is None:
        most = NONLINEAR_CHUNK if nonlinear else CHUNK
        chunk_size = min(most, max(1, -(-n // (4 * _workers_of(executor, workers)))))
    chunk_size = _validate.count(chunk_size, "chunk_size")
    if out is not None:
        check_study_directory(out, resume)  # before the lock: a user's folder stays untouched
    variant_critical_speed(vehicle, options)  # what no check foresaw fails here, not in each row
    data, columns = vehicle.to_dict(), list(samples.columns)
    manifest = dict(format=FORMAT, vehicle=data, columns=columns, options=options,
                    ride_speeds=list(ride_speeds), track=None if track is None else str(track),
                    n_variants=n, chunk_size=int(chunk_size))
    if nonlinear:  # only then: the identity of a linear study is what it was
        manifest["nonlinear"] = nonlinear
    manifest["study_id"] = _study_id(manifest, samples)
    with contextlib.nullcontext() if out is None else study_lock(out):
        # one writer at a time: two would mix their chunks (issue 17 item 2)
        store = None if out is None else _Store(out, manifest, samples, resume)
        try:
            return _run(vehicle, samples, executor, workers, progress, store, options,
                        ride_speeds, track, int(chunk_size) if store is None else
                        store.chunk_size, nonlinear)
        except Exception:
            if store is not None and not store.saved:
                store.discard()  # nothing was computed: nothing is left behind
            raise


def _run(vehicle, samples, executor, workers, progress, store, options, ride_speeds, track,
         size, nonlinear=None):
    """The study of ``samples`` in chunks of ``size``: stored chunks read, the rest run."""
    data, columns = vehicle.to_dict(), list(samples.columns)
    values, n = samples.to_numpy(), len(samples)
    results, tasks = {}, {}
    for index, start in enumerate(range(0, n, size)):
        block = values[start:start + size]
        stored = None if store is None else store.load(index, start, len(block))
        if stored is not None:
            results[index] = stored
        else:
            tasks[index] = (_run_chunk, (data, columns, start, block, options, ride_speeds,
                                         track, nonlinear), len(block))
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
                raise RuntimeError(str(error)) from None
    frame = pd.concat([results[i] for i in sorted(results)])
    frame.index = samples.index
    return ParameterStudy(pd.concat([samples, frame], axis=1), vehicle=vehicle.name,
                          computed=n - resumed, resumed=resumed)
