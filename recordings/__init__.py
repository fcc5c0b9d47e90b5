"""MCAP recordings of flightloop runs.

:mod:`recordings.recorder` is the recorder node: it subscribes to every topic of a run on the Zenoh
bus and writes each message, byte for byte, into an MCAP file (``log_time`` = sim time, ns;
``publish_time`` = wall time at reception, Unix ns). :func:`load` (:mod:`recordings.dataset`) turns a
recording into numpy arrays with units; :mod:`recordings.replay` publishes one on the bus again;
:mod:`recordings.recover` saves a cut-off one; :mod:`recordings.resim` re-simulates one. Messages of an
earlier schema version are read as current ones (:mod:`recordings.upgrade`). See README.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from recordings.dataset import Recording, load

__all__ = ["Recording", "load"]


def __getattr__(name: str) -> Any:  # numpy is imported only by those who load arrays
    if name in __all__:
        from recordings import dataset

        return getattr(dataset, name)
    raise AttributeError(f"module 'recordings' has no attribute {name!r}")
