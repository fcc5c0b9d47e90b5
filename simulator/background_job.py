"""One function call made in a child process, for work too long for the loop's tick (a synthetic pilot's
design for air commanded mid-run: 1-3 s), so the loop flies on meanwhile.

A thread would not do: the design is Python and numpy on small matrices, and under the GIL it took the
loop's time (835 overruns in a 12 s real-time run, where the run had 1-7 without it). The child is a
fresh interpreter (``python -m simulator.background_job DIR``: not a fork of a process with Zenoh's
threads, and not multiprocessing's spawn, which re-runs the parent's main module and fails in a script
without a main guard). The function and its arguments are pickled to a file in a temporary directory,
the child pickles ("ok", result) or ("error", text) back beside it and exits. ``done`` never blocks, so
the loop can ask every tick; a child that raised, died or was killed gives a ``BackgroundJobError``
naming why, and ``cancel`` kills it at once (a run that ends does not wait for a design it will not fly).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

BACKGROUND_NICENESS = 19
"""How much the child lowers its scheduling priority (``os.nice``), so the loop's process keeps a core
when the machine has few."""


class BackgroundJobError(RuntimeError):
    """The child raised (its exception's type and text), died or was cancelled."""


class BackgroundJob:
    """``function(*args)`` running in a child process from construction (both must pickle); ``elapsed_s``
    is the wall time from the start to the result (or to now)."""

    def __init__(self, function: Callable[..., Any], *args: Any) -> None:
        self._directory = tempfile.TemporaryDirectory(prefix="flightloop-job-")
        folder = Path(self._directory.name)
        (folder / "call.pickle").write_bytes(pickle.dumps((function, args)))
        self._started = time.perf_counter()
        self._finished: float | None = None
        self._reply: tuple[str, Any] | None = None
        with open(folder / "stderr.txt", "wb") as stderr:
            self._process = subprocess.Popen(
                [sys.executable, "-m", "simulator.background_job", str(folder)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=stderr,
                cwd=Path(__file__).resolve().parents[1],
            )  # fmt: skip

    @property
    def elapsed_s(self) -> float:
        """Wall time (s) the job took, or has taken so far."""
        return (self._finished or time.perf_counter()) - self._started

    def done(self) -> bool:
        """Whether the result (or the failure) is in; never blocks."""
        if self._reply is None and self._process.poll() is not None:
            self._finished = time.perf_counter()
            self._reply = self._read_reply()
            self._directory.cleanup()
        return self._reply is not None

    def _read_reply(self) -> tuple[str, Any]:
        folder = Path(self._directory.name)
        try:
            return pickle.loads((folder / "reply.pickle").read_bytes())
        except (OSError, pickle.UnpicklingError, EOFError):
            lines = (folder / "stderr.txt").read_text(errors="replace").strip().splitlines()
            why = f": {lines[-1]}" if lines else ""
            return "error", f"the process died (exit code {self._process.returncode}){why}"

    def result(self, timeout_s: float | None = None) -> Any:
        """The function's result, waiting up to ``timeout_s`` (None: as long as it takes); a
        BackgroundJobError if it raised, its process died or it did not finish in time (then it is
        killed)."""
        if not self.done():
            try:
                self._process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.cancel()
                raise BackgroundJobError(f"not finished within {timeout_s:g} s") from None
            self.done()
        status, value = self._reply
        if status != "ok":
            raise BackgroundJobError(value)
        return value

    def cancel(self) -> None:
        """Kill the child if it still runs; the job then fails."""
        if self._reply is None:
            self._process.kill()
            self._process.wait()
            self._reply, self._finished = ("error", "cancelled"), time.perf_counter()
            self._directory.cleanup()


def _main(folder: Path) -> None:
    """The child: call the pickled function, pickle its reply beside it (written whole, then renamed)."""
    os.nice(BACKGROUND_NICENESS)
    function, args = pickle.loads((folder / "call.pickle").read_bytes())
    try:
        reply: tuple[str, Any] = ("ok", function(*args))
    except Exception as error:  # any failure goes back to the parent as text
        last = traceback.extract_tb(error.__traceback__)[-1]
        reply = ("error", f"{type(error).__name__}: {error} ({Path(last.filename).name}:{last.lineno})")
    partial = folder / "reply.pickle.part"
    partial.write_bytes(pickle.dumps(reply))
    partial.rename(folder / "reply.pickle")


if __name__ == "__main__":
    _main(Path(sys.argv[1]))
