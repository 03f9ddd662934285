"""Every file railss writes goes through here: atomic, and never over what it did not write.

- A single file (CSV, figure, TOML) is written to a hidden temporary file beside the target,
  ``.NAME.tmp-PID-XXXX``, and renamed over it only when complete (``os.replace``), so a full
  disk or an interruption leaves the old file as it was. The path the user names is the one
  replaced (naming it is asking); a symlink there is followed, so the link stays a link. Only
  a regular file is ever replaced: a directory, a device (``/dev/full``), a FIFO or a socket
  there is refused, not written through (a write through is neither atomic nor undoable). A
  folder in which nothing can be written is refused before any computation (:func:`check_file`,
  :func:`check_folder`); a write that still fails names the user's path, not the temporary.
- A directory (the report) is built in a hidden staging directory beside it and installed when
  complete, whole or not at all: every target is checked before anything moves, and the files
  replaced are kept aside until the last one is in (put back should a move fail). The marker
  file of the directory lists every file railss wrote there; a later install replaces and
  removes only those, so a file the user added is never deleted.
- Staging files and directories carry the writer's process id and hold a lock while in use;
  ones left by a killed process (SIGKILL, power cut) are removed by the next write of the same
  target, ones a live process owns are left alone.
"""

import contextlib
import csv
import errno
import json
import os
import secrets
import shutil
import stat
import time
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: the process id alone tells ownership
    fcntl = None

__all__ = ["OutputError", "check_file", "check_figure", "check_folder", "atomic", "write_bytes",
           "write_text", "save_figure", "write_csv", "Staging", "clean_stale"]

#: Lock file inside a staging directory: held (flock) for as long as its writer lives.
LOCK = ".railss-lock"
#: A staging entry of an older railss (no process id in its name) is stale after this [s].
LEGACY_AGE = 3600.0


class OutputError(ValueError):
    """An output cannot be written where asked (a directory in the way, no file name)."""


def _follow(path):
    """The path to write: a symlink's target (so the link survives), else the path itself."""
    path = Path(path)
    if not path.is_symlink():
        return path
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # a loop (RuntimeError before Python 3.13)
        raise OutputError(f"{os.fspath(path)!r} is a symbolic link that cannot be followed "
                          "(a loop); railss never replaces a link: remove it or give another "
                          "name") from None


#: What a path that is not a regular file is, for the messages (stat.S_IFMT -> words).
_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISSOCK, "a socket"))


def _kind(path):
    """None if ``path`` (its links followed) is a regular file or nothing; else what it is,
    in words ("a character device"). A path that cannot be examined is left to the write."""
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):  # missing, a dangling link, a name too long, a NUL byte
        return None
    if stat.S_ISREG(mode):
        return None
    return next((words for test, words in _KINDS if test(mode)), "not a regular file")


def _unwritable(folder):
    """Why no file can be made in the existing directory ``folder`` (None if one can)."""
    if os.access(folder, os.W_OK | os.X_OK):
        return None
    try:
        if os.statvfs(folder).f_flag & os.ST_RDONLY:
            return f"the directory {str(folder)!r} is on a read-only file system"
    except OSError:
        pass
    return f"the directory {str(folder)!r} is not writable (permission denied)"


def _refuse(text, target, what):
    """The one-line refusal of ``target`` (``text`` as the user named it) as an output file:
    a directory or any other file that is not a regular one (a device, a FIFO, a socket),
    which railss never replaces; a missing or unwritable directory. None if writable."""
    where = f"{what}: {text!r}" if what else repr(text)
    kind = _kind(text) or _kind(target)  # text: /dev/stdout's kind, not its link's name
    if kind == "a directory":
        return f"{where} is a directory; give a file name in it"
    if kind is not None:
        return (f"{where} is {kind}, not a regular file; railss writes only regular files "
                "(and never replaces anything else): give a file name")
    if not target.parent.is_dir():
        return (f"{what + ': ' if what else ''}the directory {str(target.parent)!r} of "
                f"{text!r} does not exist")
    reason = _unwritable(target.parent)
    if reason is not None:
        return f"{where} cannot be written: {reason}"
    return None


def _no_name(text):
    """Whether ``text`` names no file: empty, ending in a separator, ``.`` or ``..``."""
    return not text or text.endswith((os.sep, "/")) or Path(text).name in ("", ".", "..")


def check_file(path, what="--out", suffixes=None):
    """Check, before any computation, that ``path`` can name an output file; return it.

    Refuses an empty name, a name ending in a separator, an existing directory, a path that
    exists and is not a regular file (a device such as ``/dev/full``, a FIFO, a socket: never
    replaced), a missing or unwritable parent directory and (with ``suffixes``) a file type
    not among them.
    """
    text = os.fspath(path)
    if _no_name(text):
        example = ".csv" if not suffixes else ".png" if ".png" in suffixes else suffixes[0]
        raise OutputError(f"{what}: {text!r} names no file; give a file name such as "
                          f"out{example}")
    try:
        target = _follow(text)
    except OutputError as error:
        raise OutputError(f"{what}: {error}") from None
    problem = _refuse(text, target, what)
    if problem is not None:
        raise OutputError(problem)
    if suffixes is not None and target.suffix.lower() not in suffixes:
        raise OutputError(f"{what}: {text!r} has no known file type; end it in one of "
                          f"{', '.join(sorted(suffixes))}")
    return Path(text)


def _not_a_folder(text, target):
    """What ``target`` (``text`` as named) is when it exists and is not a directory, else
    None."""
    kind = _kind(text) or _kind(target) or ("a file" if os.path.lexists(target) else None)
    return None if kind == "a directory" else kind


def _folder_problem(text, target):
    """Why ``target`` (``text`` as named) cannot be a directory output built beside it and
    installed (:class:`Staging`), in words; None if it can."""
    if not text:
        return "'' names no directory; give a directory name such as report"
    kind = _not_a_folder(text, target)
    if kind is not None:
        return f"{text!r} is {kind}, not a directory; choose another directory"
    folder = target
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent  # made on install: the nearest existing parent decides
    reason = _unwritable(folder)
    if reason is None and folder == target and target.parent.is_dir():
        reason = _unwritable(target.parent)  # where the staging directory goes
    return None if reason is None else f"{text!r} cannot be written: {reason}"


def check_folder(path, what="--out"):
    """Check, before any computation, that ``path`` can name a directory output built beside
    it and installed (:class:`Staging`, the report); return it. Refuses no name (``""``), an
    existing path that is not a directory, and a directory in which nothing can be written
    (read-only, no permission): ``path`` and its parent when it exists, else its nearest
    existing parent."""
    text = os.fspath(path)
    try:
        problem = _folder_problem(text, _follow(text))
    except OutputError as error:  # a symlink loop
        problem = str(error)
    if problem is not None:
        raise OutputError(f"{what}: {problem}")
    return Path(text)


def _figure_suffixes():
    from matplotlib.backend_bases import FigureCanvasBase
    return tuple(f".{kind}" for kind in FigureCanvasBase.get_supported_filetypes())


def check_figure(path, what="--out"):
    """:func:`check_file` for a figure: its suffix a format matplotlib writes (.png, .svg, ..)."""
    return check_file(path, what, suffixes=_figure_suffixes())


def _stage_name(target, kind="tmp"):
    return f".{target.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}"


@contextlib.contextmanager
def atomic(path, overwrite=True):
    """Yield a temporary path beside ``path``; when the block ends without error, rename it
    over ``path``. On an error nothing at ``path`` changes and the temporary is removed.

    ``overwrite=False`` refuses (FileExistsError) a path that exists. A path that exists and
    is not a regular file (a directory, a device, a FIFO, a socket) is refused
    (:class:`OutputError`) before the block runs, as is a missing or unwritable directory;
    a failure of the write itself (a full disk) is an OSError naming ``path``, not the
    temporary.
    """
    text = os.fspath(path)
    if _no_name(text):
        raise OutputError(f"{text!r} names no file; give a file name")
    target = _follow(path)
    if not overwrite and (target.exists() or Path(path).is_symlink()):
        raise FileExistsError(errno.EEXIST, "file exists; remove it first", str(path))
    problem = _refuse(text, target, None)
    if problem is not None:
        raise OutputError(problem)
    clean_stale(target)
    temporary = target.parent / (_stage_name(target) + target.suffix)
    try:
        yield temporary
        if not overwrite and target.exists():  # appeared meanwhile: keep it
            raise FileExistsError(errno.EEXIST, "file exists; remove it first", str(path))
        kind = _kind(target)
        if kind is not None:  # appeared meanwhile: never replaced
            raise OutputError(_refuse(text, target, None))
        if target.exists():  # keep the permissions of the file replaced
            os.chmod(temporary, target.stat().st_mode & 0o7777)
        os.replace(temporary, target)
    except OSError as error:
        if error.filename is not None and str(error.filename) != str(temporary):
            raise  # about another file (or ours, FileExistsError): as it is
        raise _named(error, text, target) from error
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def _named(error, text, target):
    """``error`` of writing the hidden temporary of ``target`` said of ``text``, the path the
    user named, with the reason (the same OSError subclass and errno)."""
    if error.errno in (errno.EACCES, errno.EPERM, errno.EROFS):
        reason = _unwritable(target.parent) or (error.strerror or "permission denied").lower()
    else:
        reason = error.strerror or str(error)
    named = type(error)(f"{text!r} cannot be written: {reason}")
    named.errno = error.errno
    return named


def write_with(path, write, overwrite=True):
    """``write(temporary_path)``, then the temporary renamed over ``path`` (see :func:`atomic`);
    for writers that take a path (``DataFrame.to_parquet``). Returns ``Path(path)``."""
    with atomic(path, overwrite=overwrite) as temporary:
        write(temporary)
    return Path(path)


def write_bytes(path, data, overwrite=True):
    """Write ``data`` to ``path`` atomically; returns ``Path(path)``."""
    with atomic(path, overwrite=overwrite) as temporary:
        with open(temporary, "xb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
    return Path(path)


def write_text(path, text, overwrite=True):
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``Path(path)``."""
    return write_bytes(path, text.encode("utf-8"), overwrite=overwrite)


def save_figure(figure, path, **kwargs):
    """``figure.savefig(path, **kwargs)``, atomically, the format from the suffix of ``path``."""
    kwargs.setdefault("format", Path(path).suffix[1:].lower() or None)
    with atomic(path) as temporary:
        figure.savefig(temporary, **kwargs)
    return Path(path)


def write_csv(frame, path, **kwargs):
    """``frame.to_csv(path, **kwargs)``, atomically."""
    with atomic(path) as temporary:
        frame.to_csv(temporary, **kwargs)
    return Path(path)


# -- staging directories and stale leftovers --------------------------------------------------

def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def _locked(lock_path):
    """Whether a live process holds the lock file (False if there is none)."""
    if fcntl is None or not lock_path.is_file():
        return False
    with open(lock_path, "rb") as file:
        try:
            fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(file, fcntl.LOCK_UN)
    return False


def _owned(entry):
    """Whether a live process owns the staging entry ``.NAME.tmp-PID-XXXX[...]``."""
    rest = entry.name.split(".tmp-", 1)[-1] if ".tmp-" in entry.name else (
        entry.name.split(".old-", 1)[-1])
    pid_text = rest.split("-", 1)[0]
    if not (pid_text.isdigit() and "-" in rest):  # an older railss's name: judge by age
        return time.time() - entry.lstat().st_mtime < LEGACY_AGE
    if not _pid_alive(int(pid_text)):
        return False
    lock = entry / LOCK
    if entry.is_dir() and lock.exists():
        return _locked(lock)  # the id alive but the lock free: the id was reused
    return True


def clean_stale(target):
    """Remove the staging files and directories of ``target`` that no live process owns.

    ``target``'s name may be the glob ``*`` (``folder / "*"``): those of every file there.
    """
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        return
    for pattern in (f".{target.name}.tmp-*", f".{target.name}.old-*"):
        for entry in folder.glob(pattern):
            try:
                if _owned(entry):
                    continue
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry, ignore_errors=True)
                else:
                    entry.unlink()
            except OSError:  # gone meanwhile, or not ours to remove: leave it
                continue


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _tree(folder):
    """Relative paths of every entry (files, links and folders) under ``folder``."""
    return {str(p.relative_to(folder)) for p in folder.rglob("*")}


class Staging:
    """A hidden directory beside ``out`` (its target, if ``out`` is a symlink) in which a
    directory output is built, then installed by :meth:`install` or dropped by
    :meth:`discard`. Stale staging directories of the same target are removed first. An
    ``out`` that is not a directory output (see :func:`check_folder`) is refused
    (:class:`OutputError`).
    """

    def __init__(self, out):
        self.out = _follow(out)
        problem = _folder_problem(os.fspath(out), self.out)
        if problem is not None:
            raise OutputError(problem)
        self._made = [p for p in self.out.parents if not p.is_dir()]  # removed by discard
        self.out.parent.mkdir(parents=True, exist_ok=True)
        clean_stale(self.out)
        self.path = self.out.parent / _stage_name(self.out)
        self.path.mkdir(mode=0o777 & ~_umask())
        self._lock = open(self.path / LOCK, "wb")
        if fcntl is not None:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)

    def _release(self):
        if not self._lock.closed:
            self._lock.close()

    def discard(self):
        """Remove the staging directory and everything in it, and the parent folders it
        made for ``out`` if they are still empty."""
        self._release()
        shutil.rmtree(self.path, ignore_errors=True)
        for folder in self._made:  # deepest first
            with contextlib.suppress(OSError):
                folder.rmdir()

    def install(self, marker):
        """Move the finished directory into place at ``out``, whole or not at all.

        ``marker`` names the JSON file that marks the directory as railss's; the list of every
        entry written is added to it. ``out`` missing, empty, or holding nothing but what the
        previous install wrote: replaced whole (old renamed aside, new renamed in). Otherwise
        (the user added files, or ``force`` into a user's directory) each new file replaces
        its namesake, files the previous install wrote and this one did not are removed, and
        every other file stays. Every target is checked before anything moves (a directory of
        the user's where a file goes, a file where a folder goes: :class:`OutputError`, ``out``
        untouched); should a move still fail, every file moved is put back as it was.
        """
        (self.path / LOCK).unlink()
        written = sorted(_tree(self.path))
        marker_path = self.path / marker
        data = json.loads(marker_path.read_text(encoding="utf-8"))
        data["files"] = written
        marker_path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        out = self.out
        try:
            if not out.exists():
                os.replace(self.path, out)
                return
            present = _tree(out)
            previous = written_by_railss(out, marker)
            inside = Path.cwd().resolve().is_relative_to(out.resolve())
            if not inside and present <= previous:
                self._swap()
            else:
                self._merge(previous, written, marker)
        finally:
            self._release()

    def _swap(self):
        out = self.out
        aside = out.parent / _stage_name(out, "old")
        os.replace(out, aside)
        try:
            os.replace(self.path, out)
        except BaseException:
            os.replace(aside, out)
            raise
        shutil.rmtree(aside, ignore_errors=True)

    def _check_merge(self, files, folders):
        """Refuse, before anything moves, a merge that would fail midway: a directory (or a
        device, a FIFO) where a file goes, a file where a folder goes, a folder in which
        nothing can be written."""
        out = self.out
        for name in folders:
            path = out / name
            if not os.path.lexists(path):
                continue  # made on install
            kind = _kind(path) or ("a file" if path.exists() else "a broken link")
            if kind != "a directory":
                raise OutputError(f"{str(out / name)!r} is {kind} where railss writes a "
                                  "folder; move it away (nothing was changed)")
        for name in files:
            target = out / name
            if target.is_symlink():  # a link is replaced, what it points to is not touched
                continue
            kind = _kind(target)
            if kind is not None:
                raise OutputError(f"{str(target)!r} is {kind} where railss writes a "
                                  "file; move it away (nothing was changed)")
        for folder in sorted({(out / name).parent for name in files}):
            if folder.is_dir():
                reason = _unwritable(folder)
                if reason is not None:
                    raise OutputError(f"{str(out)!r} cannot be written: {reason} (nothing "
                                      "was changed)")

    def _merge(self, previous, written, marker):
        out = self.out
        files = [p for p in written if not (self.path / p).is_dir()]
        folders = [p for p in written if (self.path / p).is_dir()]
        self._check_merge(files, folders)
        aside = out.parent / _stage_name(out, "old")  # the files replaced, until all is in
        aside.mkdir()
        moved, made = [], []  # (name, whether its old file is aside); folders made in out
        try:
            for name in sorted(files, key=lambda p: p == marker):  # the marker last
                target = out / name
                for folder in reversed(target.relative_to(out).parents[:-1]):
                    if not (out / folder).is_dir():
                        (out / folder).mkdir()
                        made.append(out / folder)
                kept = target.is_symlink() or target.exists()
                if kept:
                    (aside / name).parent.mkdir(parents=True, exist_ok=True)
                    os.replace(target, aside / name)
                moved.append((name, kept))
                os.replace(self.path / name, target)
        except BaseException:
            self._roll_back(moved, made, aside)
            raise
        shutil.rmtree(aside, ignore_errors=True)
        # what the previous install wrote and this one did not: railss's, so removed, now that
        # the new one is in whole
        for name in sorted(previous - set(written) - {marker}, reverse=True):
            path = out / name
            with contextlib.suppress(OSError):
                if path.is_dir() and not path.is_symlink():
                    path.rmdir()  # only if empty: a user's file in it keeps it
                else:
                    path.unlink()
        shutil.rmtree(self.path, ignore_errors=True)

    def _roll_back(self, moved, made, aside):
        """Put back every file a failed merge replaced (newest first) and remove the folders
        it made; what cannot be put back stays in ``aside``, renamed so that no cleaning
        removes it, and the error says where."""
        out, lost = self.out, []
        for name, kept in reversed(moved):
            target = out / name
            try:
                if not os.path.lexists(self.path / name):  # the new file arrived: it goes
                    target.unlink()
                if kept:
                    os.replace(aside / name, target)
            except OSError:
                lost.append(name)
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()
        if not lost:
            shutil.rmtree(aside, ignore_errors=True)
            return
        keep = out.parent / f".{out.name}.railss-previous-{secrets.token_hex(4)}"
        with contextlib.suppress(OSError):
            os.replace(aside, keep)
        raise OSError(f"the install into {str(out)!r} failed and {len(lost)} of its previous "
                      f"files could not be put back ({lost[0]}, ...); they are in "
                      f"{str(keep)!r}")


def written_by_railss(folder, marker):
    """The entries an earlier install listed in ``folder/marker`` (empty if none)."""
    try:
        data = json.loads((Path(folder) / marker).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return set()
    files = data.get("files") if isinstance(data, dict) else None
    if not isinstance(files, list):
        return set()
    return {str(f) for f in files if isinstance(f, str)} | {marker}


def read_pairs(path, columns):
    """A two-column CSV text file -> (first, second, rows) (track and wheel/rail profiles).

    Blank and ``#`` lines are skipped and a header allowed; a byte-order mark is fine; a file
    that is not UTF-8 text, or a malformed line, is an error naming the file (and the line).
    ``columns`` names the two columns for the messages, e.g. ``"distance [m], alignment [m]"``.
    """
    try:
        with open(path, "rb") as file:
            text = file.read().decode("utf-8-sig")  # a spreadsheet's byte-order mark is fine
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not a text CSV file (byte {error.start} is not UTF-8); "
                         f"expected two columns of numbers, {columns}") from None
    if "\0" in text:
        raise ValueError(f"{path}: not a text CSV file (it holds NUL bytes); expected two "
                         f"columns of numbers, {columns}")
    lines = text.splitlines()
    first, second, rows = [], [], []
    for number, fields in enumerate(csv.reader(lines), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        if len(fields) != 2:
            raise ValueError(f"{path}: line {number}: expected 2 columns ({columns}), got "
                             f"{len(fields)}: {','.join(fields)!r}")
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not rows:  # a header
                continue
            raise ValueError(f"{path}: line {number}: not a number: "
                             f"{','.join(fields)!r}") from None
        first.append(values[0])
        second.append(values[1])
        rows.append(f"line {number}")
    return first, second, rows
