"""Property-based fuzzing (hypothesis) of railss._files, the one write path (issue 17 items 1,
3 and 17): every writer, and commands with ``--out``, against random output targets (a new
name, a user's file, a symlink, a directory, a FIFO, a socket, a device node, a missing or
read-only folder, no name at all) and failures injected into the renames.

Properties: no traceback (only the documented errors; exit codes 0, 1, 2), nothing that is
not a regular file ever replaced, a user's file replaced only when it was named (and then
whole: old or new, never truncated), a refused or failed write changes nothing and leaves no
temporary behind; a directory output (Staging) is installed whole or not at all.

Nothing here touches a real device: device nodes are made in the scratch folder (root only).
Example counts: the hypothesis profile of tests/conftest.py.
"""

import contextlib
import errno
import io
import json
import os
import socket
import stat
import tempfile
from pathlib import Path

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from matplotlib.figure import Figure

from railss import _files
from railss.cli import main
from files_test import staged

ROOT = os.geteuid() == 0
OLD = "the user's old content\n"
#: The kinds of output target fuzzed (what the scratch folder holds at the path named).
FILE_TARGETS = ["new", "regular", "link_to_regular", "link_to_fifo", "dangling_link", "loop",
                "dir", "fifo", "socket", "device", "missing_parent", "read_only", "empty",
                "trailing_slash"]


# -- the scratch folder --------------------------------------------------------------------------

def snapshot(folder):
    """Every entry under ``folder`` (links not followed): its type, and a file's bytes or a
    link's target; a FIFO, a socket or a device by its inode, so a replaced one shows."""
    entries = {}
    for path in sorted(Path(folder).rglob("*")):
        info = os.lstat(path)
        if stat.S_ISLNK(info.st_mode):
            value = ("link", os.readlink(path))
        elif stat.S_ISREG(info.st_mode):
            value = ("file", path.read_bytes())
        elif stat.S_ISDIR(info.st_mode):
            value = ("dir", None)
        else:
            value = (stat.S_IFMT(info.st_mode), info.st_ino)
        entries[str(path.relative_to(folder))] = value
    return entries


@contextlib.contextmanager
def target(kind, suffix=".csv"):
    """A scratch folder holding an output target of ``kind``; yields (folder, the path to
    name as text, whether railss may write there)."""
    with tempfile.TemporaryDirectory() as name, contextlib.ExitStack() as stack:
        folder = Path(name)
        (folder / "keep.txt").write_text("a file of the user's beside it")
        path = folder / f"out{suffix}"
        writable = kind in ("new", "regular", "link_to_regular", "dangling_link")
        if kind == "regular":
            path.write_text(OLD)
        elif kind == "link_to_regular":
            (folder / f"real{suffix}").write_text(OLD)
            path.symlink_to(folder / f"real{suffix}")
        elif kind == "link_to_fifo":
            os.mkfifo(folder / "pipe")
            path.symlink_to(folder / "pipe")
        elif kind == "dangling_link":
            path.symlink_to(folder / f"absent{suffix}")
        elif kind == "loop":
            path.symlink_to(path)
        elif kind == "dir":
            path.mkdir()
            (path / "thesis.tex").write_text("precious")
        elif kind == "fifo":
            os.mkfifo(path)
        elif kind == "socket":
            server = stack.enter_context(socket.socket(socket.AF_UNIX))
            try:
                server.bind(str(path))
            except OSError:  # the scratch path is too long for a socket's name
                os.mkfifo(path)
        elif kind == "device":
            try:
                os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 7))  # /dev/full's numbers
            except OSError:  # not root, or not allowed here: a FIFO is as much not a file
                os.mkfifo(path)
        elif kind == "missing_parent":
            path = folder / "absent" / f"out{suffix}"
        elif kind == "read_only":
            (folder / "ro").mkdir()
            path = folder / "ro" / f"out{suffix}"
            (folder / "ro").chmod(0o555)
            stack.callback((folder / "ro").chmod, 0o755)
            if ROOT:  # permissions do not bind root: the folder is read-only to os.access
                access = os.access
                patch = stack.enter_context(pytest.MonkeyPatch.context())
                patch.setattr(os, "access", lambda p, mode, **kw: False if (
                    Path(p) == folder / "ro" and mode & os.W_OK) else access(p, mode, **kw))
        text = {"empty": "", "trailing_slash": str(folder / "sub") + os.sep}.get(kind, str(path))
        yield folder, text, writable


def failing_replace(fail_at):
    """``os.replace`` failing (EIO) at its ``fail_at``-th call (0: never)."""
    replace, calls = os.replace, []

    def stand_in(source, destination, *args, **kwargs):
        calls.append(destination)
        if len(calls) == fail_at:
            raise OSError(errno.EIO, "Input/output error")
        return replace(source, destination, *args, **kwargs)

    return stand_in


def figure():
    fig = Figure(figsize=(1, 1), dpi=20)
    fig.add_subplot().plot([0, 1])
    return fig


#: Every single-file writer of railss._files: (name, call, the bytes it writes or None).
WRITERS = {
    "write_text": (lambda p: _files.write_text(p, "new text\n"), b"new text\n"),
    "write_bytes": (lambda p: _files.write_bytes(p, b"new bytes"), b"new bytes"),
    "write_bytes_no_overwrite": (lambda p: _files.write_bytes(p, b"nb", overwrite=False), b"nb"),
    "write_csv": (lambda p: _files.write_csv(pd.DataFrame({"a": [1.5]}), p, index=False),
                  b"a\n1.5\n"),
    "write_with": (lambda p: _files.write_with(p, lambda t: Path(t).write_bytes(b"w")), b"w"),
    "save_figure": (lambda p: _files.save_figure(figure(), p, format="png"), None),
    "check_file": (lambda p: _files.check_file(p), None),
}
#: What a writer may raise: a refusal or an error of the file system, one line each.
EXPECTED = (_files.OutputError, OSError)


def no_leftovers(folder):
    """No staging file or folder, no backup of an install, left anywhere in ``folder``."""
    left = [str(p.relative_to(folder)) for p in Path(folder).rglob(".*")
            if any(part in p.name for part in (".tmp-", ".old-", ".railss-previous-"))]
    assert left == [], left


# -- the properties --------------------------------------------------------------------------------

@settings(suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(FILE_TARGETS), fail_at=st.sampled_from([0, 0, 1]))
def test_any_target_of_any_writer_is_written_whole_or_left_as_it_was(kind, fail_at):
    for writer in sorted(WRITERS):  # each on a fresh target of the kind
        written_whole_or_left(kind, writer, fail_at)


def written_whole_or_left(kind, writer, fail_at):
    call, content = WRITERS[writer]
    with target(kind) as (folder, text, writable), pytest.MonkeyPatch.context() as patch:
        before = snapshot(folder)
        patch.setattr(os, "replace", failing_replace(fail_at))
        try:
            call(text)
            failed = False
        except EXPECTED as error:
            failed = True
            message = str(error)
            assert "\n" not in message and ".tmp-" not in message, message
            assert repr(text) in message, message  # the user's path, not a temporary's
        patch.undo()
        after = snapshot(folder)
        no_leftovers(folder)
        if not writable:  # a non-regular file, a folder in the way: never replaced
            assert failed, (kind, writer)
        if writer == "write_bytes_no_overwrite" and kind in ("regular", "link_to_regular",
                                                             "dangling_link"):
            assert failed
        if failed or writer == "check_file":
            assert after == before, (kind, writer)
            return
        assert fail_at == 0
        written = Path(text).resolve()  # a link's file: the link stays a link
        assert stat.S_ISREG(os.lstat(written).st_mode)
        assert content is None or written.read_bytes() == content
        if "link" in kind:
            assert after[Path(text).name] == before[Path(text).name]
        changed = {name for name in set(before) | set(after)
                   if before.get(name) != after.get(name)}
        assert changed <= {str(written.relative_to(Path(folder).resolve()))}, changed


#: Directory outputs: what the scratch folder holds where a Staging installs.
FOLDER_TARGETS = ["new", "report", "report_with_user_file", "report_blocked", "user_dir",
                  "regular", "fifo", "link_to_report", "read_only", "missing_parent"]
NEW_FILES = ["report.html", "data/summary.json", "data/a.csv", "data/new.csv", "figures/a.png"]
OLD_FILES = ["report.html", "data/summary.json", "data/a.csv", "data/old.csv"]
MARKER = ".railss-marker"


def install(out, files, text):
    staged(out, files, marker=MARKER, text=text)  # files_test's installer, this marker


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(FOLDER_TARGETS), fail_at=st.integers(0, 12))
def test_any_directory_output_is_installed_whole_or_not_at_all(kind, fail_at):
    with target("new" if kind not in ("regular", "fifo", "read_only", "missing_parent")
                else kind, suffix="") as (folder, text, _):
        out = Path(text)
        if kind.startswith("report") or kind == "link_to_report":
            real = folder / "real" if kind == "link_to_report" else out
            install(real, OLD_FILES, "old")
            if kind == "link_to_report":
                out.symlink_to(real, target_is_directory=True)
            if kind == "report_with_user_file":
                (real / "data" / "mine.csv").write_text("mine")
            if kind == "report_blocked":  # the user's folder where a file goes
                (real / "data" / "a.csv").unlink()
                (real / "data" / "a.csv").mkdir()
                (real / "data" / "a.csv" / "mine.txt").write_text("mine")
        elif kind == "user_dir":
            out.mkdir()
            (out / "thesis.tex").write_text("precious")
        if kind == "missing_parent":
            out = folder / "absent" / "deeper" / "out"  # made on install
        before = snapshot(folder)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(os, "replace", failing_replace(fail_at))
            try:
                install(out, NEW_FILES, "new")
                failed = False
            except EXPECTED as error:
                failed = True
                assert "\n" not in str(error) and ".tmp-" not in str(error), str(error)
        after = snapshot(folder)
        no_leftovers(folder)
        if kind in ("regular", "fifo", "read_only", "report_blocked"):
            assert failed, kind
        if failed:
            assert after == before, kind
            return
        real = out.resolve()
        for name in NEW_FILES:
            assert (real / name).read_text() == f"new {name}"
        listed = set(json.loads((real / MARKER).read_text())["files"])
        assert listed == set(NEW_FILES) | {"data", "figures", MARKER}
        assert not (real / "data" / "old.csv").exists()  # the old report's, not written again
        for name, value in before.items():  # the user's files all kept
            if name.endswith(("thesis.tex", "mine.csv", "keep.txt")):
                assert after[name] == value, name


#: Cheap commands (a tenth of a second once warm) with an output file.
COMMANDS = [["simulate", "--speed", "30", "--duration", "0.1", "--out"],
            ["sweep", "--parameter", "gamma", "--values", "0.1,0.2", "--out"]]


def run_main(argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse: usage errors
            code = exit_.code
    return code, err.getvalue()


@settings(suppress_health_check=[HealthCheck.too_slow], max_examples=15)
@given(kind=st.sampled_from(FILE_TARGETS), command=st.sampled_from(COMMANDS))
def test_any_out_of_a_command_is_written_or_refused_in_one_line(kind, command):
    with target(kind) as (folder, text, writable):
        before = snapshot(folder)
        code, err = run_main(command + [text])
        after = snapshot(folder)
        assert code in (0, 1, 2) and "Traceback" not in err and "internal error" not in err, err
        no_leftovers(folder)
        if code:
            assert code == 2 or len(err.strip().splitlines()) == 1, err
            assert ".tmp-" not in err and after == before, (kind, err)
        assert (code == 0) == writable, (kind, code, err)
        if code == 0:
            written = Path(text).resolve()
            assert stat.S_ISREG(os.lstat(written).st_mode) and written.read_text() != OLD


#: Report targets refused before anything is computed (a whole report takes minutes).
REFUSED_REPORT_TARGETS = ["regular", "link_to_fifo", "loop", "dir", "fifo", "socket", "device",
                          "read_only", "empty"]


@settings(suppress_health_check=[HealthCheck.too_slow], max_examples=10)
@given(kind=st.sampled_from(REFUSED_REPORT_TARGETS))
def test_a_report_out_that_cannot_be_a_report_is_refused_before_computing(kind):
    with target(kind, suffix="") as (folder, text, _), pytest.MonkeyPatch.context() as patch:
        import railss
        patch.setattr(railss.StabilityStudy, "run", lambda *a, **k: pytest.fail("computed"))
        before = snapshot(folder)
        code, err = run_main(["report", "--out", text, "-q"])
        assert code == 1 and len(err.strip().splitlines()) == 1, (kind, err)
        assert "railss report: error: " in err and "Traceback" not in err, err
        assert snapshot(folder) == before
        no_leftovers(folder)
