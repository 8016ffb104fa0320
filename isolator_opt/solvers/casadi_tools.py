"""CasADi plumbing shared by the solvers: IDAS integrators, JIT compilation, zero-copy calls, C-level stderr.

Everything here is safe to use from several threads of one process:

- **JIT once per machine.** A compiled integrator or map is built in a
  subprocess and kept on disk (:mod:`isolator_opt.solvers.jit_cache`): later
  processes load it, a Ctrl-C during the compile stops it cleanly, and
  nothing is written into the working directory.
- **One buffer per thread.** A :class:`BufferedFunction` owns its input and
  output memory, so one instance must not be called from two threads at once.
  The solvers cache their CasADi Functions per process (building and
  compiling them once) and take a buffer of each per thread through
  :func:`thread_buffer`.
- **The solvers' own messages.** SUNDIALS writes its error messages to file
  descriptor 2 from C; casadi writes its warnings (an IPOPT solve stopped by
  Ctrl-C, for one: measured) through Python's ``sys.stderr``.
  :func:`captured_c_stderr` takes both while a solver runs and hands back the
  text, so that callers can summarise it in their results instead of
  printing it. The redirection of descriptor 2 is of the process: while any
  thread captures, whatever any thread writes there is captured too (the
  capture of one call then holds the messages of every call that ran at the
  same time). What goes through ``sys.stderr`` is taken from the capturing
  thread only, the one casadi writes from.
"""

from __future__ import annotations

import contextlib
import os
import re
import sys
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from . import casadi_hotpath
from .jit_cache import FALLBACKS, JitUnavailable, compiled_or_plain

__all__ = [
    "BufferedFunction",
    "CapturedText",
    "JitUnavailable",
    "captured_c_stderr",
    "idas_integrator",
    "idas_options",
    "idas_status",
    "jit_options",
    "output_grid",
    "speed_notes",
    "pointwise_map",
    "thread_buffer",
]


def output_grid(duration: float, output_interval: float) -> np.ndarray:
    """Output times from 0 to ``duration`` (inclusive) at ``output_interval`` spacing (s)."""
    n = max(1, int(round(duration / output_interval)))
    return np.linspace(0.0, duration, n + 1)


# --------------------------------------------------------------------------- IDAS


GAP_ABSTOL_FACTOR = 1e-2
"""The plunger gaps' absolute tolerance, as a multiple of ``solver.abstol``."""
RATE_ABSTOL_FACTOR = 100.0
"""The rates' (heave, tilt and gap rates) absolute tolerance, as a multiple of ``solver.abstol``."""


def idas_options(
    reltol: float,
    abstol: float,
    max_num_steps: int,
    jit: bool,
    n_algebraic: int = 2,
    rate_factor: float = RATE_ABSTOL_FACTOR,
    device_states: int = 0,
) -> dict[str, Any]:
    """IDAS options for the landing DAE (8 states: heave, tilt, two plunger gaps and their rates).

    Parameters
    ----------
    reltol, abstol : float
        IDAS's tolerances: ``abstol`` for the heave and tilt, ``1e-2 * abstol``
        for the plunger gaps, ``100 * abstol`` for the rates (see below).
    max_num_steps : int
        Step limit per output interval.
    jit : bool
        Compile the DAE residual and its Jacobian with the system C compiler.
    n_algebraic : int
        Algebraic variables after the 8 states (the contact forces).
    rate_factor : float
        The rates' absolute tolerance over ``abstol`` (:data:`RATE_ABSTOL_FACTOR`;
        the sensitivity integrations use 1, see :mod:`isolator_opt.solvers.sensitivity`).
    device_states : int
        A compensator's states after the eight (m and m/s): ``abstol`` each.
    """
    # the contact forces are stiff barrier functions of the gaps: keeping them in
    # IDAS's local error test halves the step size for no gain in the states or
    # in a_G (measured: 7672 -> 3688 steps, same peak to 1e-4 m/s2)
    # the plunger gaps are states so that the relative error test resolves a
    # loaded contact's gap of 1e-8 m; their absolute tolerance is 1e-2 of the
    # others' (measured: 1 and 0.1 let IDAS fail to converge at small
    # smoothing, 1e-2 did not and cost no extra steps; the same for the gap
    # rates tripled the steps)
    gap_tol = GAP_ABSTOL_FACTOR * abstol
    # the rates (m/s, rad/s) get 100x: at 1e-8 m/s IDAS resolved the creep of
    # equipment at rest (measured on a 20 x 20 Fig. 7 grid: 30 % fewer steps at
    # 100x, every peak still within 0.15 % of a run at reltol 1e-9)
    rate_tol = rate_factor * abstol
    abstolv = [abstol, abstol, gap_tol, gap_tol, rate_tol, rate_tol, rate_tol, rate_tol]
    abstolv += [abstol] * device_states + [abstol] * n_algebraic
    opts: dict[str, Any] = {
        "reltol": reltol,
        "abstol": abstol,
        "abstolv": abstolv,
        "max_num_steps": max_num_steps,
        "suppress_algebraic": True,
        # SUNDIALS's own warnings off (its error messages still reach stderr from C);
        # failures reach the caller as SolverError with the IDAS status
        "disable_internal_warnings": True,
    }
    if jit:
        # compiled DAE residual and Jacobian: about 30 % faster per landing, 0.2-1 s to compile
        opts.update(jit_options())
    return opts


def idas_status(message: str) -> str:
    """The IDAS flag (e.g. ``IDA_CONV_FAIL``) in a CasADi error message, else ``"IDAS_FAILED"``."""
    found = re.findall(r"IDA_[A-Z_]+", message)
    return found[-1] if found else "IDAS_FAILED"


def idas_integrator(name: str, dae: dict[str, Any], grid: np.ndarray, opts: dict[str, Any]) -> ca.Function:
    """casadi's IDAS from ``grid[0]`` with outputs at ``grid[1:]``.

    With ``opts["jit"]`` (set by :func:`jit_options`) the integrator is
    compiled once per machine and kept (:func:`isolator_opt.solvers.jit_cache.compiled`):
    later calls, processes and runs load it.

    Where it cannot be compiled (no compiler, no writable cache), the plain
    integrator is returned and the reason kept for a note
    (:func:`speed_notes`).
    """
    casadi_hotpath.install()  # once per process: casadi's per-call clock() and Ctrl-C check out of the way
    n = dae["x"].numel() + dae["z"].numel()
    if "abstolv" in opts and len(opts["abstolv"]) != n:
        # casadi 3.8 does not check it: a short vector is read past its end (measured: a tight run that
        # hung, failed or passed from one process to the next)
        raise ValueError(f"abstolv has {len(opts['abstolv'])} entries, the DAE {n} states and algebraic variables")
    plain_opts = {k: v for k, v in opts.items() if k not in ("jit", "compiler", "jit_options")}
    plain = ca.integrator(name, "idas", dae, float(grid[0]), grid[1:], plain_opts)
    if not opts.get("jit"):
        return plain
    build = {"t0": float(grid[0]), "grid": [float(t) for t in grid[1:]], "opts": plain_opts}
    return compiled_or_plain("integrator", plain, {**build, "flags": list(opts["jit_options"]["flags"])})


def speed_notes() -> list[str]:
    """One line for each speed-up this process could not have (casadi's hot path, compiled code), else none."""
    notes = [casadi_hotpath.STATUS.note()] if casadi_hotpath.STATUS.note() else []
    notes += [f"note: running uncompiled code, several times slower ({reason})" for reason in FALLBACKS]
    return notes


def jit_options(flags: tuple[str, ...] = ("-O3",)) -> dict[str, Any]:
    """The options that ask :func:`idas_integrator` to compile (with the system C compiler, these flags)."""
    return {"jit": True, "compiler": "shell", "jit_options": {"flags": list(flags), "verbose": False}}


def pointwise_map(fn: ca.Function, n_points: int, jit: bool) -> ca.Function:
    """``fn(t, x, z, p)`` on ``n_points`` points at once, ``p`` shared (not repeated); compiled if ``jit``.

    Compiled as a whole, the loop over the points included: a compiled point
    function called from casadi's map pays casadi's per-call overhead at every
    point (measured on a 60 s landing's 12,001 points: 4.8 ms that way, 1.8 ms
    this way). One compilation per grid size.
    """
    mapped = fn.map(f"{fn.name()}_map", "serial", n_points, [3], [])
    if not jit:
        return mapped
    ins = [ca.MX.sym(name, mapped.sparsity_in(i)) for i, name in enumerate(mapped.name_in())]
    whole = ca.Function(mapped.name(), ins, mapped.call(ins), mapped.name_in(), mapped.name_out())
    return compiled_or_plain("function", whole, {"flags": ["-O3"]})


# --------------------------------------------------------------------------- zero-copy calls


class BufferedFunction:
    """Zero-copy evaluation of a CasADi Function on preallocated NumPy arrays.

    Converting large NumPy arrays to and from CasADi matrices costs about
    60 ns per number in casadi 3.8 (0.2 s for one landing's outputs on a
    0.5 ms grid); :meth:`casadi.Function.buffer` writes straight into NumPy
    memory instead. Inputs and outputs are the Function's column-major
    nonzeros. One instance is not thread-safe: take one per thread with
    :func:`thread_buffer`.
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._buffer, self._trigger = function.buffer()
        self.args = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.res = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        for i, arg in enumerate(self.args):
            self._buffer.set_arg(i, memoryview(arg))
        for j, res in enumerate(self.res):
            self._buffer.set_res(j, memoryview(res))

    def __call__(self, **inputs: Any) -> list[np.ndarray]:
        """Evaluate with named inputs, each an array of the input's shape (others keep their values).

        Returns the outputs' column-major nonzeros as flat arrays, which the
        next call overwrites.
        """
        names = self.function.name_in()
        for name, value in inputs.items():
            self.args[names.index(name)][:] = np.ravel(value, order="F")
        self._trigger()
        return self.res

    def stats(self) -> dict[str, Any]:
        """The Function's statistics after the last evaluation."""
        return self._buffer.stats()


_THREAD = threading.local()


def thread_buffer(function: ca.Function) -> BufferedFunction:
    """This thread's :class:`BufferedFunction` of ``function`` (made on first use, then reused)."""
    buffers: dict[int, BufferedFunction] = _THREAD.__dict__.setdefault("buffers", {})
    entry = buffers.get(id(function))
    if entry is None or entry.function is not function:  # an id may be reused once a Function is gone
        entry = buffers[id(function)] = BufferedFunction(function)
    return entry


# --------------------------------------------------------------------------- C-level stderr


@dataclass
class CapturedText:
    """What reached file descriptor 2 during a :func:`captured_c_stderr` block (filled when it ends)."""

    text: str = ""
    lines: list[str] = field(default_factory=list)

    def summary(self, limit: int = 3) -> str:
        """The first ``limit`` distinct lines and how many lines there were in all ("" if none)."""
        if not self.lines:
            return ""
        distinct = list(dict.fromkeys(self.lines))
        shown = "; ".join(distinct[:limit])
        more = f" (+{len(distinct) - limit} more kinds)" if len(distinct) > limit else ""
        return f"{len(self.lines)} line(s): {shown}{more}"


class _Stderr:
    """The process's one redirection of descriptor 2, shared by nested and concurrent captures."""

    lock = threading.Lock()
    depth = 0
    saved: int | None = None
    sink: Any = None  # a binary temporary file
    pid: int | None = None  # the process the state belongs to (a forked child starts afresh)
    python: Any = None  # the _RoutedStderr standing in for sys.stderr while any thread captures


_capturing = threading.local()  # .buffers: the lists of the capturing thread's open blocks


def release_stderr() -> bool:
    """Undo the redirection of :func:`captured_c_stderr` if it is still in place; True if it was.

    For the command line once an exception has ended the computation: a
    Ctrl-C raised inside the capture's own set-up or restore (between two of
    its statements) skips the rest of it and leaves descriptor 2 pointing at
    the capture file, so that the "interrupted" line went there (measured:
    exit 130 with an empty stderr, once in a CI run of the interrupted-sizing
    test). No solver runs by then, so the redirection is stale whatever its
    count says.
    """
    with _Stderr.lock:
        _capturing.buffers = []
        if _Stderr.pid != os.getpid() or _Stderr.saved is None:
            return False
        if sys.stderr is _Stderr.python:
            sys.stderr = _Stderr.python.original
        _Stderr.python = None
        os.dup2(_Stderr.saved, 2)
        os.close(_Stderr.saved)
        _Stderr.saved, _Stderr.depth = None, 0
        return True


class _RoutedStderr:
    """``sys.stderr`` while captures run: a capturing thread's writes go to its blocks, others' pass through."""

    def __init__(self, original: Any) -> None:
        self.original = original

    def write(self, text: str) -> int:
        buffers = getattr(_capturing, "buffers", None)
        if buffers:
            for buffer in buffers:  # nested blocks each see the text, as with descriptor 2
                buffer.append(text)
            return len(text)
        return self.original.write(text)

    def flush(self) -> None:
        with contextlib.suppress(Exception):
            self.original.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.original, name)


@contextlib.contextmanager
def captured_c_stderr() -> Iterator[CapturedText]:
    """Take what the solvers write to stderr during the block (descriptor 2 and ``sys.stderr``); yield its text.

    SUNDIALS writes to file descriptor 2 from C, casadi through Python's
    ``sys.stderr`` (module docstring). Python's own ``sys.stderr`` is flushed
    first, so that nothing written before the block lands in it. Nested and
    concurrent blocks share one redirection; each gets the text written while
    it ran (of ``sys.stderr``: by its own thread).
    """
    captured = CapturedText()
    mine: list[str] = []
    with _Stderr.lock:
        if _Stderr.pid != os.getpid():
            _Stderr.sink, _Stderr.pid, _Stderr.depth, _Stderr.saved = tempfile.TemporaryFile(), os.getpid(), 0, None
            _Stderr.python = None
        if _Stderr.depth == 0:
            with contextlib.suppress(Exception):
                sys.stderr.flush()
            _Stderr.sink.seek(0)
            _Stderr.sink.truncate()
            _Stderr.saved = os.dup(2)
            os.dup2(_Stderr.sink.fileno(), 2)
            _Stderr.python = _RoutedStderr(sys.stderr)
            sys.stderr = _Stderr.python
        _Stderr.depth += 1
        start = os.lseek(_Stderr.sink.fileno(), 0, os.SEEK_CUR)
    if not hasattr(_capturing, "buffers"):
        _capturing.buffers = []
    _capturing.buffers.append(mine)
    try:
        yield captured
    finally:
        if _capturing.buffers:  # empty once release_stderr() has undone the capture
            _capturing.buffers.pop()  # blocks of one thread nest, so the last is this one
        with _Stderr.lock:
            fd = _Stderr.sink.fileno()
            end = os.lseek(fd, 0, os.SEEK_CUR)
            raw = os.pread(fd, max(0, end - start), start) if end > start else b""
            _Stderr.depth = max(0, _Stderr.depth - 1)
            if _Stderr.depth == 0 and _Stderr.saved is not None:
                if sys.stderr is _Stderr.python:  # unless something replaced it meanwhile, which then stays
                    sys.stderr = _Stderr.python.original
                _Stderr.python = None
                os.dup2(_Stderr.saved, 2)
                os.close(_Stderr.saved)
                _Stderr.saved = None
        captured.text = raw.decode("utf-8", "replace") + "".join(mine)
        captured.lines = [line.strip() for line in captured.text.splitlines() if line.strip()]
