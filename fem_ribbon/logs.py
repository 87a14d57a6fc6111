"""fem_ribbon's log: the package loggers, a rank-0 filter, a console, and a status line.

Every module logs on `logging.getLogger(__name__)` (the "fem_ribbon.<module>" hierarchy) and
never installs a handler: a program that imports fem_ribbon sees its INFO lines only if it
configures logging.  The CLI and the demos (user scripts) call `configure()`, which puts one
console handler on the "fem_ribbon" logger (not on the root logger, whose filter
compat.quiet_jit_logs owns, and where ffcx's logging.basicConfig() handler would print every
record a second time: "fem_ribbon" stops propagation).

Under MPI the console passes INFO and below on rank 0 of COMM_WORLD only, one copy of each
line, except records logged with `extra=ANY_RANK` (a sweep's cases finish on every rank);
warnings and errors pass from every rank, tagged "[rank r]" when there are several, except
those logged with `extra=ONCE` (a collective failure, which every rank logs alike).

A record logged with `extra=progress(done, total)` is one step of a run (a load step, a
continuation point, a sweep case): on a terminal (stderr a TTY) it rewrites one status line in
place; in a pipe or file (CI logs) it is a plain line like any other.
"""
import contextlib
import logging
import shutil
import sys

__all__ = ["ROOT", "ANY_RANK", "ONCE", "RankFilter", "Console", "Progress", "configure", "quiet",
           "capture", "progress"]

ROOT = "fem_ribbon"
ANY_RANK = {"any_rank": True}  # extra= of a record every rank prints (not only rank 0)
ONCE = {"once": True}  # extra= of a warning or error every rank logs alike: rank 0 prints it


def progress(done, total, any_rank=False):
    """extra= of a record that is step `done` of `total` (floats allowed: a load fraction)."""
    return {"progress": (done, total), "any_rank": any_rank}


def _world():
    from mpi4py import MPI
    return MPI.COMM_WORLD


class RankFilter(logging.Filter):
    """Passes INFO and below on rank 0 only (or with extra=ANY_RANK); warnings and errors on
    every rank (but extra=ONCE: a collective failure), with the rank in record.rank_tag when
    there are several ranks."""

    def __init__(self, comm=None):
        super().__init__()
        comm = comm or _world()
        self.rank, self.size = comm.rank, comm.size

    def filter(self, record):
        if record.levelno >= logging.WARNING and not getattr(record, "once", False):
            record.rank_tag = f"[rank {self.rank}] " if self.size > 1 else ""
            return True
        return self.rank == 0 or getattr(record, "any_rank", False)


def _isatty(stream):
    try:
        return stream.isatty()
    except (AttributeError, ValueError):  # no such method, or a closed stream
        return False


class Progress:
    """One status line on a terminal, rewritten in place with \\r; writes nothing to a pipe or
    a file.  Hand-written: tqdm is not installed and rich is no dependency of fem_ribbon, and
    a status line is a dozen lines."""
    BAR = 20  # characters of the bar

    def __init__(self, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.live = _isatty(self.stream)
        self.shown = False

    def show(self, done, total, text=""):
        """Rewrite the status line: a bar for done/total, then `text` cut to the width."""
        if not self.live:
            return
        share = min(max(done / total, 0.0), 1.0) if total else 0.0
        filled = round(share * self.BAR)
        line = f"[{'#' * filled}{'-' * (self.BAR - filled)}] {100 * share:3.0f}% {text.strip()}"
        width = shutil.get_terminal_size().columns - 1
        self.stream.write("\r" + line[:width] + "\033[K")  # \033[K: erase the old line's tail
        self.stream.flush()
        self.shown = True

    def end(self):
        """Leave the status line as it stands (a newline), if one is shown."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


class Console(logging.Handler):
    """INFO lines on stdout (as print did), warnings and errors on stderr, progress records on
    the status line when stderr is a terminal; streams looked up at each record (redirects)."""

    def __init__(self, comm=None, status=None):
        super().__init__()
        self.addFilter(RankFilter(comm))
        self.status = Progress() if status is None else status

    def format(self, record):
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            text = f"{getattr(record, 'rank_tag', '')}{record.levelname}: {text}"
        if record.exc_info:
            text += "\n" + logging.Formatter().formatException(record.exc_info)
        return text

    def emit(self, record):
        try:
            text = self.format(record)
            stream = sys.stderr if record.levelno >= logging.WARNING else sys.stdout
            step = getattr(record, "progress", None)
            if step is not None and self.status.live:
                self.status.show(*step, text)
                if _isatty(stream):  # the terminal shows it on the status line only
                    return
            elif _isatty(stream):
                self.status.end()  # a line on the terminal goes below the status line
            stream.write(text + "\n")
            stream.flush()
        except Exception:  # noqa: BLE001 - logging's own convention: report, never raise
            self.handleError(record)


def configure(level=logging.INFO, comm=None):
    """Print fem_ribbon's log on the console (the CLI, demos, scripts): one Console handler on
    the "fem_ribbon" logger, replacing an earlier configure's; returns it."""
    logger = logging.getLogger(ROOT)
    for h in [h for h in logger.handlers if isinstance(h, Console)]:
        logger.removeHandler(h)
    handler = Console(comm)
    handler.setLevel(level)  # also when capture() lowers the logger's level
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False  # the root logger's handlers (ffcx's basicConfig) would repeat it
    return handler


@contextlib.contextmanager
def quiet(level=logging.WARNING):
    """No fem_ribbon record below `level` inside (a sweep's per-case solves, tests)."""
    logger = logging.getLogger(ROOT)
    old = logger.level
    logger.setLevel(max(level, logger.getEffectiveLevel()))
    try:
        yield
    finally:
        logger.setLevel(old)


class _Lines(logging.Handler):
    def __init__(self, lines):
        super().__init__()
        self.lines = lines

    def emit(self, record):
        self.lines.append(record.getMessage())


@contextlib.contextmanager
def capture(level=logging.INFO):
    """The messages fem_ribbon logs inside, at `level` and above, as a list of str: for
    programs that read a run's lines (benchmarks; tests use pytest's caplog).  A configured
    console still prints them; nothing reaches the root logger's handlers."""
    logger = logging.getLogger(ROOT)
    lines = []
    handler = _Lines(lines)
    handler.setLevel(level)
    old = logger.level, logger.propagate
    logger.addHandler(handler)
    logger.setLevel(min(level, logger.getEffectiveLevel()))
    logger.propagate = False
    try:
        yield lines
    finally:
        logger.removeHandler(handler)
        logger.setLevel(old[0])
        logger.propagate = old[1]
