"""Guards of a dataset folder: one writer at a time, and "complete" checked on the files.

:func:`folder_lock` is an exclusive, non-blocking ``flock`` on the folder itself.
The lock is taken on the folder's own file descriptor, so no lock file is added
to the dataset, and the kernel releases it when the holder exits in any way
(``kill -9`` included): a stale lock cannot outlive its process. Recording
processes are spawned, not forked, so they never hold it.
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from servonet.data.check import check_dataset
from servonet.errors import DatasetError

__all__ = ["confirm_complete", "folder_lock"]


@contextmanager
def folder_lock(folder: Path) -> Iterator[Path]:
    """Holds the exclusive lock of ``folder`` (created when missing) for the ``with`` block.

    A folder this call created is removed again if it is still empty at the end (a run
    refused before writing anything leaves nothing behind).

    Raises:
        DatasetError: ``folder`` exists and is not a folder, or another process holds the lock.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise DatasetError(f"out={folder} exists and is not a folder; choose another out")
    created = not folder.exists()
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    locked = False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise DatasetError(
                f"out={folder} is being written by another servonet-collect right now; nothing was touched. "
                "Wait for it to finish (rerunning the same command then resumes or confirms it), or choose another out"
            ) from None
        locked = True
        yield folder
    finally:
        if locked and created and not any(folder.iterdir()):
            folder.rmdir()  # still held: no other collection can be writing into it
        os.close(fd)


def confirm_complete(folder: Path) -> None:
    """A folder whose meta.json says complete must still hold every file it lists: checked on the files.

    Raises:
        DatasetError: naming the first problems (a deleted or damaged frame, an edited labels.csv).
    """
    problems = check_dataset(folder, decode=False)
    if problems:
        listed = "; ".join(str(p) for p in problems[:3])
        raise DatasetError(
            f"out={folder} is marked complete but {len(problems)} problem(s) were found, e.g. {listed}. "
            f"Nothing was touched; `servonet-data check {folder}` lists them. Collect into a new out "
            "(or delete this folder and rerun)"
        )
