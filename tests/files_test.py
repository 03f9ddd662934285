"""Issue 17 items 1, 3 and 17: railss._files never replaces what is not a regular file, installs
a report whole or not at all, and names the user's path (and why) when it cannot write.

Each test failed on the code before the fix (fdafcf7). Nothing here writes to a real device:
where a test names ``/dev/full``, ``os.replace`` stands in so that even the old code, run as
root, could not have replaced it.
"""

import errno
import json
import os
import shutil
import stat
import sys
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.figure import Figure

import railss
from railss import _files, report_html
from railss.report_html import MARKER
from report_helpers import quick_save
from reliability_test import SMALL, run  # the same small report and command runner

ROOT = os.geteuid() == 0
#: A sweep the command line takes seconds to compute: the refusals must come before it.
SWEEP = ["sweep", "--parameter", "gamma", "--values", "0.05:0.3:4"]
#: A reduced report (reports here are about their files: figures stand in undrawn).
def one_line(err, command):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"railss {command}: error: "), err
    assert "Traceback" not in err
    return lines[0]


def tree(folder):
    """Every entry under ``folder``: a file's bytes, a folder's "<dir>"."""
    return {str(p.relative_to(folder)): "<dir>" if p.is_dir() else p.read_bytes()
            for p in sorted(Path(folder).rglob("*"))}


def writers(path):
    """One call of every single-file writer of railss._files, each writing ``path``."""
    figure = Figure()
    figure.add_subplot().plot([0, 1])
    return {
        "write_text": lambda: _files.write_text(path, "text"),
        "write_bytes": lambda: _files.write_bytes(path, b"bytes"),
        "write_csv": lambda: _files.write_csv(pd.DataFrame({"a": [1.0]}), path, index=False),
        "save_figure": lambda: _files.save_figure(figure, path, format="png"),
        "write_with": lambda: _files.write_with(path, lambda p: Path(p).write_text("w")),
    }


@pytest.fixture
def no_sweep(monkeypatch):
    """The sweep the refused commands would compute: it must not start."""
    import railss.stability
    started = []
    monkeypatch.setattr(railss.stability, "critical_speed_sweep",
                        lambda *a, **k: started.append(a) or pytest.fail("computed"))
    return started


@pytest.fixture
def no_study(monkeypatch):
    """The study a refused report would run: it must not start."""
    monkeypatch.setattr(railss.StabilityStudy, "run", lambda *a, **k: pytest.fail("computed"))


@pytest.fixture
def no_replace(monkeypatch):
    """``os.replace`` refusing to run: a writer that reaches it has not refused in time."""
    calls = []

    def refuse(source, target, *args, **kwargs):
        calls.append((source, target))
        raise AssertionError(f"os.replace({source}, {target}) reached")

    monkeypatch.setattr(os, "replace", refuse)
    return calls


# -- 1. a device, a FIFO, a socket is never replaced ------------------------------------------

@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.csv"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("writer", sorted(writers("x")))
def test_1_a_fifo_is_never_replaced_by_any_writer(fifo, writer):
    call = writers(fifo)[writer]
    with pytest.raises(_files.OutputError, match=r"pipe\.csv' is a named pipe \(FIFO\), not a "
                                                 "regular file"):
        call()
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert [p.name for p in fifo.parent.iterdir()] == ["pipe.csv"]  # no temporary left


def test_1_a_symlink_to_a_fifo_is_refused_a_link_to_a_file_followed(tmp_path, fifo):
    link = tmp_path / "link.csv"
    link.symlink_to(fifo)
    with pytest.raises(_files.OutputError, match="named pipe"):
        _files.check_file(link)
    with pytest.raises(_files.OutputError, match="named pipe"):
        _files.write_text(link, "x")
    assert link.is_symlink() and stat.S_ISFIFO(os.stat(link).st_mode)
    real, other = tmp_path / "real.csv", tmp_path / "other.csv"
    real.write_text("old")
    other.symlink_to(real)
    _files.write_text(other, "new")  # unchanged: the link stays, its file is written
    assert other.is_symlink() and real.read_text() == "new"


def test_1_sweep_out_a_fifo_is_one_line_before_computing(capsys, fifo, no_sweep):
    code, out, err = run(capsys, *SWEEP, "--out", fifo)
    assert code == 1 and out == ""
    assert "--out: " in one_line(err, "sweep") and "is a named pipe (FIFO)" in err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and no_sweep == []


def test_1_dev_full_is_refused_before_opening(capsys, no_replace, no_sweep):
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    with pytest.raises(_files.OutputError, match="'/dev/full' is a character device"):
        _files.check_file("/dev/full")
    for writer, call in writers("/dev/full").items():
        with pytest.raises(_files.OutputError, match="character device"):
            call()
    code, _, err = run(capsys, *SWEEP, "--out", "/dev/full")
    assert code == 1 and "--out: '/dev/full' is a character device" in one_line(err, "sweep")
    code, _, err = run(capsys, "locus", "--out", "/dev/null", "--n-speeds", "3")
    assert code == 1 and "--out: '/dev/null' is a character device" in one_line(err, "locus")
    assert no_replace == [] and no_sweep == []
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert not [p for p in os.listdir("/dev") if ".tmp-" in p]


def test_1_a_device_node_in_a_scratch_folder_stays(tmp_path, capsys, no_sweep):
    node = tmp_path / "full.csv"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 7))  # /dev/full's numbers
    except (PermissionError, OSError) as error:
        pytest.skip(f"cannot make a device node here: {error}")
    code, _, err = run(capsys, *SWEEP, "--out", node)
    assert code == 1 and "is a character device" in one_line(err, "sweep")
    with pytest.raises(_files.OutputError, match="character device"):
        _files.write_text(node, "x")
    assert stat.S_ISCHR(os.lstat(node).st_mode) and os.listdir(tmp_path) == ["full.csv"]


def test_1_a_socket_is_never_replaced(tmp_path):
    import socket
    path = tmp_path / "s.csv"
    with socket.socket(socket.AF_UNIX) as server:
        try:
            server.bind(str(path))
        except OSError as error:  # a path too long for a socket's name
            pytest.skip(f"cannot bind a socket here: {error}")
        with pytest.raises(_files.OutputError, match="is a socket, not a regular file"):
            _files.write_text(path, "x")
    assert stat.S_ISSOCK(os.lstat(path).st_mode)


def test_1_a_directory_output_that_is_not_a_directory_is_refused(tmp_path, fifo, no_study):
    with pytest.raises(_files.OutputError, match="named pipe.*not a directory"):
        _files.Staging(fifo)
    with pytest.raises(report_html.ReportError, match="named pipe.*not a directory"):
        railss.report("seed", fifo, **SMALL)
    mine = tmp_path / "mine.txt"
    mine.write_text("mine")
    with pytest.raises(_files.OutputError, match="is a file, not a directory"):
        _files.Staging(mine)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and mine.read_text() == "mine"
    assert sorted(os.listdir(tmp_path)) == ["mine.txt", "pipe.csv"]


# -- 3. a report is installed whole or not at all -----------------------------------------------

def staged(out, files, marker=MARKER, text="railss"):
    """Install a directory of ``files`` at ``out`` as the report does; returns what was meant."""
    staging = _files.Staging(out)
    try:
        for name in files:
            (staging.path / name).parent.mkdir(parents=True, exist_ok=True)
            (staging.path / name).write_text(f"{text} {name}")
        (staging.path / marker).write_text(json.dumps({"from": text}))
        staging.install(marker)
    except BaseException:
        staging.discard()
        raise


OLD = ["report.html", "data/summary.json", "data/a.csv", "data/old_mode.csv", "figures/a.png"]
NEW = ["report.html", "data/summary.json", "data/a.csv", "data/new_mode.csv", "figures/a.png",
       "figures/new.png"]


@pytest.fixture
def earlier(tmp_path):
    """An earlier report at tmp_path/r with a user's file in it (so the install merges)."""
    out = tmp_path / "r"
    staged(out, OLD, text="old")
    (out / "data" / "mine.csv").write_text("mine")
    return out


def test_3_a_users_folder_where_a_file_goes_is_refused_before_anything_moves(earlier):
    (earlier / "data" / "a.csv").unlink()
    (earlier / "data" / "a.csv").mkdir()  # the user's, with a file in it
    (earlier / "data" / "a.csv" / "kept.txt").write_text("kept")
    before = tree(earlier)
    with pytest.raises(_files.OutputError, match=r"data/a\.csv' is a directory where railss "
                                                 r"writes a file; move it away"):
        staged(earlier, NEW, text="new")
    assert tree(earlier) == before  # the old report whole: page, marker, mode files
    assert sorted(os.listdir(earlier.parent)) == ["r"]


def test_3_a_users_file_where_a_folder_goes_is_refused(tmp_path):
    out = tmp_path / "r"
    staged(out, ["report.html"], text="old")
    (out / "figures").write_text("a file of the user's")
    before = tree(out)
    with pytest.raises(_files.OutputError, match="figures' is a file where railss writes a "
                                                 "folder"):
        staged(out, NEW, text="new")
    assert tree(out) == before and sorted(os.listdir(tmp_path)) == ["r"]


@pytest.mark.parametrize("fail_at", [1, 4, 9, 12])
def test_3_a_move_failing_midway_puts_the_old_report_back(earlier, monkeypatch, fail_at):
    before = tree(earlier)
    replace, count = os.replace, []

    def failing(source, target, *args, **kwargs):
        count.append(target)
        if len(count) == fail_at:
            raise OSError(errno.EIO, "Input/output error")
        return replace(source, target, *args, **kwargs)

    monkeypatch.setattr(os, "replace", failing)
    with pytest.raises(OSError, match="Input/output error"):
        staged(earlier, NEW, text="new")
    monkeypatch.setattr(os, "replace", replace)
    assert len(count) >= fail_at
    assert tree(earlier) == before
    assert sorted(os.listdir(earlier.parent)) == ["r"]  # no backup, no staging left


def test_3_a_successful_merge_removes_stale_files_and_lists_exactly_its_own(earlier):
    staged(earlier, NEW, text="new")
    files = json.loads((earlier / MARKER).read_text())["files"]
    assert set(files) == set(NEW) | {"data", "figures", MARKER}
    assert not (earlier / "data" / "old_mode.csv").exists()
    assert (earlier / "data" / "new_mode.csv").read_text() == "new data/new_mode.csv"
    assert (earlier / "data" / "mine.csv").read_text() == "mine"
    assert sorted(os.listdir(earlier.parent)) == ["r"]


@pytest.mark.slow
def test_3_a_manchester_report_over_a_blocked_seed_report_changes_nothing(tmp_path,
                                                                          monkeypatch):
    monkeypatch.setattr(report_html, "save_figure", quick_save)
    out = tmp_path / "D"
    railss.report("seed", out, **SMALL)
    victim = out / "data" / "stability_map.csv"
    victim.unlink()
    victim.mkdir()
    (victim / "mine.txt").write_text("mine")
    before = tree(out)
    with pytest.raises(report_html.ReportError, match="stability_map.csv' is a directory"):
        railss.report("manchester", out, nonlinear=False, **SMALL)  # the write path only
    assert tree(out) == before
    assert json.loads((out / MARKER).read_text())["vehicle"] == "seed"
    assert sorted(os.listdir(tmp_path)) == ["D"]


# -- 17. a directory that cannot be written: refused first, named, with the reason -------------

@pytest.fixture
def read_only(tmp_path):
    if ROOT:
        pytest.skip("root writes into a read-only (0o555) directory: permissions do not apply")
    folder = tmp_path / "ro"
    folder.mkdir()
    (folder / "old.csv").write_text("old")
    folder.chmod(0o555)
    yield folder
    folder.chmod(0o755)


def test_17_a_read_only_directory_is_refused_before_computing(read_only, capsys, no_sweep):
    code, _, err = run(capsys, *SWEEP, "--out", read_only / "l.csv")
    line = one_line(err, "sweep")
    assert code == 1 and f"--out: '{read_only / 'l.csv'}' cannot be written" in line
    assert "is not writable (permission denied)" in line and ".tmp-" not in line
    with pytest.raises(_files.OutputError, match="not writable"):
        _files.write_text(read_only / "old.csv", "new")
    assert os.listdir(read_only) == ["old.csv"] and no_sweep == []


def test_17_a_report_into_a_read_only_directory_is_refused_before_computing(read_only,
                                                                           no_study):
    with pytest.raises(report_html.ReportError, match="not writable"):
        railss.report("seed", read_only / "report", **SMALL)


@pytest.fixture
def unwritable(tmp_path, monkeypatch):
    """A folder that ``os.access`` says cannot be written (as a read-only one, for root too)."""
    folder = tmp_path / "ro"
    folder.mkdir()
    access = os.access
    monkeypatch.setattr(os, "access", lambda path, mode, **kw: (
        False if Path(path) == folder and mode & os.W_OK else access(path, mode, **kw)))
    return folder


def test_17_unwritable_is_refused_early_for_files_and_folders(unwritable, capsys, no_sweep):
    code, _, err = run(capsys, *SWEEP, "--out", unwritable / "l.csv", "--plot",
                       unwritable / "l.png")
    assert code == 1 and "l.csv' cannot be written: the directory" in one_line(err, "sweep")
    with pytest.raises(_files.OutputError, match="not writable"):
        _files.check_folder(unwritable / "report")
    with pytest.raises(_files.OutputError, match="not writable"):
        _files.check_folder(unwritable / "new" / "report")  # made there: the parent decides
    assert os.listdir(unwritable) == [] and no_sweep == []


def test_17_a_late_write_failure_names_the_users_path_and_why(tmp_path, monkeypatch, capsys):
    out = tmp_path / "l.png"
    monkeypatch.setattr(Figure, "savefig", lambda self, path, **kw: (_ for _ in ()).throw(
        PermissionError(errno.EACCES, "Permission denied", str(path))))
    figure = Figure()
    with pytest.raises(PermissionError) as caught:
        _files.save_figure(figure, out)
    text = str(caught.value)
    assert text.startswith(f"{str(out)!r} cannot be written: ") and ".tmp-" not in text
    assert caught.value.errno == errno.EACCES
    code, _, err = run(capsys, "bode", "--speed", "30", "--out", out)
    line = one_line(err, "bode")
    assert code == 1 and f"{str(out)!r} cannot be written: permission denied" in line
    assert ".l.png.tmp" not in line and os.listdir(tmp_path) == []


def test_17_a_read_only_file_system_says_so(tmp_path, monkeypatch):
    out = tmp_path / "x.csv"

    def read_only_fs(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system", str(args[0]))

    monkeypatch.setattr(pd.DataFrame, "to_csv", lambda self, path, **kw: read_only_fs(path))
    with pytest.raises(OSError, match=r"x\.csv' cannot be written: read-only file system"):
        _files.write_csv(pd.DataFrame({"a": [1]}), out)
    assert os.listdir(tmp_path) == []


def test_17_a_full_disk_names_the_users_path(tmp_path, monkeypatch):
    out = tmp_path / "x.txt"
    out.write_text("old")
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(
        OSError(errno.ENOSPC, "No space left on device")))
    with pytest.raises(OSError, match=r"x\.txt' cannot be written: No space left on device"):
        _files.write_text(out, "new")
    assert out.read_text() == "old" and os.listdir(tmp_path) == ["x.txt"]


@pytest.mark.skipif(not ROOT or not shutil.which("setpriv"),
                    reason="as root: a process without root's override of permissions")
def test_17_a_read_only_directory_for_root_without_its_override(tmp_path):
    """As root (CI's containers, where chmod does not bind root): the real read-only
    directory, for a railss process that has dropped CAP_DAC_OVERRIDE (setpriv)."""
    import subprocess
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o555)
    folder.chmod(0o555)
    code = ("import sys; from railss.cli import main; sys.exit(main(sys.argv[1:]))")
    done = subprocess.run(
        ["setpriv", "--bounding-set=-dac_override,-dac_read_search,-fowner", sys.executable,
         "-c", code, *SWEEP, "--out", str(folder / "l.csv")], capture_output=True, text=True,
        env={**os.environ, "PYTHONPATH": str(Path(railss.__file__).parents[1])})
    if "setpriv:" in done.stderr:  # not allowed in this container
        pytest.skip(done.stderr.strip())
    folder.chmod(0o755)
    assert done.returncode == 1, done.stderr
    line = one_line(done.stderr, "sweep")
    assert "l.csv' cannot be written: the directory" in line and "not writable" in line
    assert os.listdir(folder) == []


# -- found by tests/fuzz_files_test.py ------------------------------------------------------------

def test_a_name_ending_in_a_separator_is_no_file_for_every_writer(tmp_path):
    for call in writers(str(tmp_path / "sub") + os.sep).values():
        with pytest.raises(_files.OutputError, match="names no file"):
            call()
    assert os.listdir(tmp_path) == []  # not a file "sub"


def test_a_symlink_loop_is_one_line_everywhere(tmp_path, capsys, no_study):
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    for call in [lambda: _files.check_file(loop), lambda: _files.write_text(loop, "x"),
                 lambda: _files.Staging(loop), lambda: _files.check_folder(loop)]:
        with pytest.raises(_files.OutputError, match="symbolic link that cannot be followed"):
            call()
    code, _, err = run(capsys, "report", "--out", loop, "-q")
    assert code == 1 and "cannot be followed" in one_line(err, "report")
    assert os.listdir(tmp_path) == ["loop"] and loop.is_symlink()


def test_a_failed_staging_leaves_no_folder_it_made(tmp_path, unwritable):
    out = tmp_path / "a" / "b" / "report"
    staging = _files.Staging(out)
    staging.discard()
    assert os.listdir(tmp_path) == ["ro"]
    with pytest.raises(_files.OutputError, match="not writable"):
        _files.Staging(unwritable / "report")
    assert os.listdir(unwritable) == []
