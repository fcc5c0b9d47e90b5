"""File rotation: when the recorder starts a new file, and what the files are called.

Without a split the recording is the one file given. With ``--split-size MB`` and/or ``--split-time
S`` the files are ``<stem>-0000<suffix>``, ``<stem>-0001<suffix>``, ... (sorting by name is sorting by
time); each is a complete MCAP with its own schemas, channels, metadata and attachments. A new file
starts after the write that makes the current one reach the size (MB = 10**6 bytes of closed chunks)
or the age (wall time, s), whichever comes first.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import IO


@dataclass(frozen=True)
class PartFiles:
    """Names and opens the files of one recording; decides when to start the next."""

    out: str
    split_size_bytes: int | None = None
    split_time_s: float | None = None

    @property
    def splitting(self) -> bool:
        return self.split_size_bytes is not None or self.split_time_s is not None

    def path(self, index: int) -> str:
        """The path of file ``index`` (0-based)."""
        if not self.splitting:
            return self.out
        target = Path(self.out)
        return str(target.with_name(f"{target.stem}-{index:04d}{target.suffix or '.mcap'}"))

    def open(self, index: int) -> IO[bytes]:
        """Open file ``index`` for writing (truncating it); raises OSError."""
        return open(self.path(index), "wb")

    def due(self, bytes_written: int, age_s: float) -> bool:
        """Whether a file of this size (bytes) and age (s) should be closed for the next one."""
        if self.split_size_bytes is not None and bytes_written >= self.split_size_bytes:
            return True
        return self.split_time_s is not None and age_s >= self.split_time_s
