"""fem_ribbon.logs: the rank-0 filter, quiet(), a library that prints nothing unconfigured,
and the status line (written on a terminal only)."""
import io
import logging
import os
import pty
import shutil
import subprocess
import sys
import types

import pytest

from conftest import ROOT
from fem_ribbon import logs

ELASTICA = str(ROOT / "demos" / "elastica" / "elastica.toml")


@pytest.fixture
def package_logger():
    """The "fem_ribbon" logger, restored after the test (configure changes it)."""
    logger = logging.getLogger(logs.ROOT)
    saved = logger.level, logger.propagate, logger.handlers[:]
    yield logger
    logger.setLevel(saved[0])
    logger.propagate = saved[1]
    logger.handlers[:] = saved[2]


def env():
    return dict(os.environ, PYTHONPATH=str(ROOT), OMPI_ALLOW_RUN_AS_ROOT="1",
                OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def record(level, **extra):
    r = logging.LogRecord("fem_ribbon.x", level, __file__, 1, "message", (), None)
    r.__dict__.update(extra)
    return r


def test_rank_filter_passes_info_on_rank_0_and_warnings_everywhere_tagged():
    rank1 = logs.RankFilter(types.SimpleNamespace(rank=1, size=2))
    rank0 = logs.RankFilter(types.SimpleNamespace(rank=0, size=2))
    assert rank0.filter(record(logging.INFO)) and not rank1.filter(record(logging.INFO))
    assert rank1.filter(record(logging.INFO, **logs.ANY_RANK))
    warning = record(logging.WARNING)
    assert rank1.filter(warning) and warning.rank_tag == "[rank 1] "
    # a collective failure, which every rank logs alike, is printed once
    assert rank0.filter(record(logging.ERROR, **logs.ONCE))
    assert not rank1.filter(record(logging.ERROR, **logs.ONCE))
    serial = record(logging.WARNING)
    assert logs.RankFilter(types.SimpleNamespace(rank=0, size=1)).filter(serial)
    assert serial.rank_tag == ""


TWO_RANKS = """
import logging
from mpi4py import MPI
from fem_ribbon import logs
logs.configure()
log = logging.getLogger("fem_ribbon.test")
rank = MPI.COMM_WORLD.rank
log.info("hello from rank %d", rank)
if rank == 1:
    log.warning("trouble on rank 1")
log.info("case done on rank %d", rank, extra=logs.ANY_RANK)
log.error("collective failure", extra=logs.ONCE)
"""


@pytest.mark.mpi
def test_two_ranks_print_one_copy_of_info_and_a_tagged_warning_from_rank_1():
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        pytest.skip("mpirun not installed")
    r = subprocess.run([mpirun, "-n", "2", "--oversubscribe", sys.executable, "-c", TWO_RANKS],
                       capture_output=True, text=True, env=env(), cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    out = r.stdout.splitlines()
    assert [line for line in out if "hello" in line] == ["hello from rank 0"]
    assert sorted(line for line in out if "case done" in line) == [
        "case done on rank 0", "case done on rank 1"]
    assert "[rank 1] WARNING: trouble on rank 1" in r.stderr.splitlines()
    assert r.stderr.count("collective failure") == 1


def test_console_lines_and_quiet(package_logger, capsys):
    logs.configure(comm=types.SimpleNamespace(rank=0, size=1))
    log = logging.getLogger("fem_ribbon.test")
    log.info("before")
    with logs.quiet():
        log.info("inside")
        log.warning("a warning inside")
    log.info("after")
    captured = capsys.readouterr()
    assert captured.out.splitlines() == ["before", "after"]
    assert captured.err.splitlines() == ["WARNING: a warning inside"]
    assert package_logger.level == logging.INFO  # quiet() put the level back


def test_capture_collects_the_lines_and_prints_nothing_unconfigured(package_logger, capsys):
    log = logging.getLogger("fem_ribbon.test")
    with logs.capture() as lines:
        log.info("one %d", 1)
        log.debug("not at INFO")
    log.info("outside")
    assert lines == ["one 1"]
    assert capsys.readouterr() == ("", "")
    assert package_logger.propagate and not package_logger.handlers


# a small elastica solved by the library, with or without the console
RUN = f"""
import sys
from fem_ribbon.scene import load_scene
from fem_ribbon.simulation import run
if sys.argv[1] == "configured":
    from fem_ribbon import logs
    logs.configure()
run(load_scene({ELASTICA!r}, ["mesh.elements=16", "load.steps=2", "output.xdmf=false",
                             "output.picture=false"]), None)
print("solved")
"""


def test_the_library_prints_nothing_unless_configured():
    quiet = subprocess.run([sys.executable, "-c", RUN, "bare"], capture_output=True, text=True,
                           env=env(), cwd=ROOT, timeout=600)
    assert quiet.returncode == 0, quiet.stderr
    assert quiet.stdout == "solved\n" and "step" not in quiet.stderr, quiet.stdout + quiet.stderr
    loud = subprocess.run([sys.executable, "-c", RUN, "configured"], capture_output=True,
                          text=True, env=env(), cwd=ROOT, timeout=600)
    assert loud.returncode == 0, loud.stderr
    lines = loud.stdout.splitlines()
    assert "1 MPI rank(s)" in lines[0]  # the console names the ranks first
    assert sum(line.lstrip().startswith("step") for line in lines) == 2
    assert lines[-1] == "solved"


def test_progress_writes_nothing_off_a_terminal(package_logger, capsys):
    stream = io.StringIO()
    status = logs.Progress(stream)
    status.show(1, 4, "step 1")
    status.end()
    assert not status.live and stream.getvalue() == ""
    # the console then prints a progress record as a plain line (a CI log)
    console = logs.Console(types.SimpleNamespace(rank=0, size=1), status=status)
    package_logger.handlers[:] = [console]
    package_logger.setLevel(logging.INFO)
    logging.getLogger("fem_ribbon.test").info("  step   1", extra=logs.progress(1, 4))
    assert capsys.readouterr().out == "  step   1\n" and stream.getvalue() == ""


def read_all(fd):
    chunks = []
    os.set_blocking(fd, False)
    while True:
        try:
            chunk = os.read(fd, 4096)
        except (BlockingIOError, OSError):
            break
        if not chunk:
            break
        chunks.append(chunk)
    return b"".join(chunks).decode()


def test_progress_rewrites_one_line_on_a_terminal():
    master, slave = pty.openpty()
    with os.fdopen(slave, "w") as tty:
        status = logs.Progress(tty)
        assert status.live
        for k in (1, 2, 3):
            status.show(k, 4, f"step {k}")
        status.end()
        text = read_all(master)
    os.close(master)
    # three rewrites of one line (\r, no newline between them), then one newline at the end
    assert text.count("\r") - text.count("\r\n") == 3
    body = text.replace("\r\n", "\n")
    assert body.count("\n") == 1 and body.endswith("\n")
    last = body.rstrip("\n").split("\r")[-1]
    assert last.startswith("[###############-----]  75% step 3")
