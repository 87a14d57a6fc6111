"""Render pictures in a separate process.

VTK's wheel and Debian's dolfinx/PETSc stack load different C++ runtimes; in one process the
scalar bar's std::regex aborts.  A child process that never imports dolfinx avoids that.  The
child is started once and kept (it serves one picture per request line on its stdin), because
starting VTK's first render window costs more than a render itself; a child that died is
started again for the next picture.
Usage (internal): python -m fem_ribbon.results.render_process --serve [--warm]
"""
import atexit
import json
import os
import select
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["render_ribbon_in_subprocess", "finish_pictures", "close_renderer", "start_renderer"]

_ARRAYS = ("x", "d1", "d3", "eta", "V_minus", "V_plus", "scalars")
TIMEOUT = 300.0  # [s] for one picture
_child = None


def _renderer(warm=False):
    """The running child process, started on first use (`warm`: see start_renderer)."""
    global _child
    if _child is None or _child.poll() is not None:
        # its stderr (VTK's warnings) goes to a file: a pipe nobody reads would fill and block it
        log = tempfile.TemporaryFile(mode="w+")
        _child = subprocess.Popen([sys.executable, "-m", "fem_ribbon.results.render_process",
                                   "--serve"] + (["--warm"] if warm else []),
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                  stderr=log, text=True, bufsize=1)
        _child.log = log
    return _child


def start_renderer():
    """Start the child now (if it is not running), for a picture asked for later: while the
    caller computes, it imports VTK and renders a tiny picture of its own (VTK's first render
    in a process sets up the render window and its shaders, which costs more than a render
    itself), so the first real picture costs what a later one does."""
    _renderer(warm=True)


def close_renderer():
    """Stop the child process (also done at exit)."""
    global _child
    if _pending:
        finish_pictures()
    if _child is not None and _child.poll() is None:
        _child.stdin.close()
        try:
            _child.wait(timeout=10)
        except subprocess.TimeoutExpired:
            _child.kill()
    if _child is not None:
        _child.log.close()
    _child = None


def _at_exit():
    """At the interpreter's exit: collect the queued pictures, then end the child's input and
    leave it to exit on its own (VTK's teardown costs most of a second, and every picture is
    written once it has answered)."""
    global _child
    if _pending:
        finish_pictures()
    if _child is not None and _child.poll() is None:
        _child.stdin.close()
    _child = None


atexit.register(_at_exit)


_pending = []  # (png path, temporary directory) of requests sent and not yet answered
_failed = []   # (png path, error) of answers collected but not yet reported


def render_ribbon_in_subprocess(path, options=None, wait=True, **arrays):
    """render_ribbon(path, **arrays, **options) in the child interpreter; raises on failure.

    With wait=False the request is queued and this returns at once (the child renders while
    the caller computes); `finish_pictures()` collects the answers, and any later call
    collects the earlier ones first."""
    tmp = tempfile.TemporaryDirectory()
    npz = Path(tmp.name) / "ribbon.npz"
    np.savez(npz, **{k: np.asarray(v) for k, v in arrays.items()})
    request = json.dumps({"npz": str(npz), "png": str(path), "options": options or {}})
    if _pending and _child is not None and _child.poll() is not None:
        _failed.extend(finish_pictures())  # their child died: collect them before a new one
    child = _renderer()
    try:
        child.stdin.write(request + "\n")
        child.stdin.flush()
    except BrokenPipeError:
        pass  # the answer below finds it dead and says so
    _pending.append((Path(path), tmp))
    if wait:
        errors = finish_pictures()
        mine = [e for p, e in errors if p == Path(path)]
        _failed.extend((p, e) for p, e in errors if p != Path(path))
        if mine:
            raise RuntimeError(mine[0])
    return Path(path)


def finish_pictures():
    """Wait for every queued picture: [(path, error message)] of those that failed (and of
    earlier ones not yet reported)."""
    errors = list(_failed)
    _failed.clear()
    while _pending:
        path, tmp = _pending.pop(0)
        child = _child
        ready = child is not None and select.select([child.stdout], [], [], TIMEOUT)[0]
        answer = child.stdout.readline() if ready else ""
        tmp.cleanup()
        if not answer:  # died or hung: say why; the queued ones are lost with it
            err = ""
            if child is not None:
                child.kill()
                child.log.seek(0)
                err = child.log.read()[-2000:]
            errors += [(path, f"picture rendering failed: the render process "
                              f"{'died' if ready else 'gave no answer'}: {err}")]
            errors += [(p, "picture rendering failed: the render process died before it")
                       for p, t in _pending]
            for _, t in _pending:
                t.cleanup()
            _pending.clear()
            close_renderer()
            break
        reply = json.loads(answer)
        if reply.get("error"):
            errors.append((path, f"picture rendering failed: {reply['error']}"))
    return errors


def _warm_up(render_ribbon):
    """Render a tiny strip into a temporary file (start_renderer); a failure is left for the
    first real picture to report."""
    S = np.linspace(0.0, 1.0, 3)
    along, across = np.tile([1.0, 0.0, 0.0], (3, 1)), np.tile([0.0, 1.0, 0.0], (3, 1))
    x = np.stack([S, 0.0 * S, 0.1 * S * (1.0 - S)], axis=1)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            render_ribbon(Path(tmp) / "warm.png", x, across, along, 0.0 * S, -0.1 + 0.0 * S,
                          0.1 + 0.0 * S, scalars=S, scalars_name="warm-up", title="warm-up",
                          window_size=(64, 48))
        except Exception:  # noqa: BLE001 - e.g. no pyvista: the real request answers with it
            pass


def _serve(warm=False):
    """Answer each request line {npz, png, options} with {"ok": png} or {"error": text}; with
    `warm`, render a tiny picture first (start_renderer)."""
    replies = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # whatever VTK prints goes to stderr, not into the replies
    from .picture import render_ribbon
    if warm:
        _warm_up(render_ribbon)
    for line in sys.stdin:
        try:
            job = json.loads(line)
            data = np.load(job["npz"])
            render_ribbon(job["png"], **{k: data[k] for k in data.files}, **job["options"])
            reply = {"ok": job["png"]}
        except Exception as err:  # noqa: BLE001 - the parent reports it and goes on
            reply = {"error": f"{type(err).__name__}: {err}"}
        replies.write(json.dumps(reply) + "\n")
        replies.flush()


if __name__ == "__main__":
    if sys.argv[1:] not in (["--serve"], ["--serve", "--warm"]):
        sys.exit("usage: python -m fem_ribbon.results.render_process --serve [--warm]")
    _serve(warm=sys.argv[2:] == ["--warm"])
