"""Export of a recording to CSV: one file per topic, with units in the header.

``<dir>/<topic>.csv`` (slashes in the topic name become ``__``: ``foxglove__tf.csv``); the first
columns are ``t_s`` (sim time, s) and ``wall_s`` (reception, Unix s); a header cell is
``column [unit]`` when the column has a unit. Floats are written with ``repr`` precision, so a CSV
holds exactly the values of the log. Parquet is not offered: pyarrow is not a dependency.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from recordings.dataset import Recording, Topic


def _header(name: str, unit: str) -> str:
    return f"{name} [{unit}]" if unit else name


def _cells(array: np.ndarray) -> list[str]:
    if array.dtype.kind == "f":
        return [repr(float(v)) for v in array]
    return [str(v) for v in array.tolist()]


def write_topic_csv(topic: Topic, path: str | os.PathLike[str]) -> None:
    """Write one topic as CSV at ``path``."""
    columns = {"t_s": (topic.t_s, "s"), "wall_s": (topic.wall_s, "s")}
    columns.update({name: (array, topic.units[name]) for name, array in topic.columns.items()})
    cells = [_cells(array) for array, _unit in columns.values()]
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow([_header(name, unit) for name, (_a, unit) in columns.items()])
        writer.writerows(zip(*cells, strict=True))


def export_csv(recording: Recording, directory: str | os.PathLike[str]) -> list[Path]:
    """Write every topic of ``recording`` into ``directory`` (created); return the files written."""
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for name, topic in recording.topics.items():
        path = folder / f"{name.replace('/', '__')}.csv"
        write_topic_csv(topic, path)
        written.append(path)
    return written
