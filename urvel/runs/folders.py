"""Run folders: written as a whole, by one urvel at a time, and cleaned up after a kill.

- A run is built in a hidden sibling, ``<parent>/.<name>.urvel-tmp-<pid>/``, and swapped in when it is
  complete, so ``<name>/`` holds the old complete run or the new one, never a mix.
- ``<parent>/.<name>.urvel-lock`` is flock-ed for the whole run, with the holder's pid in it: a second
  urvel on the same folder is refused. The kernel drops a flock when its process dies, so kill -9 never
  leaves a stale lock.
- Only a urvel run folder (nothing in it but a run's files) is replaced; any other folder is refused,
  never clobbered.
- Whoever holds a name's lock removes that name's temp folders left by dead processes.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import re
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager, suppress
from pathlib import Path

from urvel.errors import FolderInUse, RunError

# What a run folder may hold: the run's files, and the report and figures `urvel report` adds.
RUN_FILES = frozenset(
    {"summary.json", "scenario.yaml", "series.npz", "run.mcap", "run.rrd", "report.md", "figures"}
)
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.urvel-(?P<kind>tmp|old)-(?P<pid>\d+)$")
_LOCK = re.compile(r"^\.(?P<name>.+)\.urvel-lock$")


def hidden(folder: Path, kind: str) -> Path:
    """``<parent>/.<name>.urvel-<kind>``: urvel's own names beside a folder."""
    return folder.with_name(f".{folder.name}.urvel-{kind}")


def is_urvel_name(name: str) -> bool:
    """A lock file or temp folder of urvel's (see ``hidden``)."""
    return bool(_LEFTOVER.match(name) or _LOCK.match(name))


def describe(exc: OSError) -> str:
    return "permission denied" if isinstance(exc, PermissionError) else exc.strerror or str(exc)


def _is_run_entry(name: str) -> bool:
    if name.startswith(".") and name.endswith(".partial"):  # temp files of urvel 0.1, written in place
        name = name[1 : -len(".partial")]
    return name in RUN_FILES


def check_replaceable(folder: Path, shown: Path | None = None) -> None:
    """Raise RunError unless ``folder`` is absent, empty, or holds nothing but a urvel run's files."""
    shown = shown or folder
    if not os.path.lexists(folder):
        return
    if not folder.is_dir():
        raise RunError(f"{shown}: a file is in the way of the run folder")
    try:
        other = sorted(n for n in os.listdir(folder) if not _is_run_entry(n))
    except OSError as exc:
        raise RunError(f"{shown}: {describe(exc)}") from None
    if other:
        raise RunError(f"{shown}: not a urvel run folder (it holds {other[0]}): choose another --out")


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie does not)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


class FolderLock:
    """The lock of one folder: ``<parent>/.<name>.urvel-lock``, flock-ed, with the holder's pid in it."""

    def __init__(self, folder: Path, shown: Path | None = None):
        self.path = hidden(folder, "lock")
        self.shown = shown or folder
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock, or raise a one-line RunError naming the process that holds it."""
        try:
            got = self.try_acquire()
        except OSError as exc:
            raise RunError(f"{self.shown}: {describe(exc)}") from None
        if not got:
            holder = self.holder()
            who = f"urvel process {holder}" if holder else "another urvel process"
            raise FolderInUse(f"{self.shown}: in use by {who}")

    def try_acquire(self) -> bool:
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                return False
            except OSError as exc:  # a file system without flock (some network mounts): run unlocked
                if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                    os.close(fd)
                    raise
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # its holder removed it on release: lock the file now at that name
        with suppress(OSError):  # the pid is for the message only: a full disk must not stop the run
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        self._fd = fd
        return True

    def holder(self) -> int | None:
        for _ in range(20):  # the holder writes its pid just after it locks
            try:
                text = self.path.read_text().strip()
            except OSError:
                return None
            if text.isdigit():
                return int(text)
            time.sleep(0.01)
        return None

    def release(self) -> None:
        if self._fd is None:
            return
        with suppress(OSError):  # removed while held, so that no one can lock the removed file
            os.unlink(self.path)
        os.close(self._fd)
        self._fd = None


def remove_leftovers(parent: Path, name: str) -> None:
    """Remove what dead urvel processes left for ``parent/name`` (call it holding that name's lock):
    temp folders go; a run set aside by a swap that was cut short goes back in place."""
    try:
        entries = sorted(os.listdir(parent))
    except OSError:
        return
    for entry in entries:
        m = _LEFTOVER.match(entry)
        if not m or m["name"] != name or pid_alive(int(m["pid"])):
            continue
        if m["kind"] == "old" and not os.path.lexists(parent / name):
            with suppress(OSError):
                os.rename(parent / entry, parent / name)
                continue
        shutil.rmtree(parent / entry, ignore_errors=True)


def clean_folder(folder: Path) -> None:
    """Remove what dead urvel processes left inside ``folder`` (a sweep folder), each name under its lock."""
    try:
        names = {m["name"] for n in os.listdir(folder) if (m := _LEFTOVER.match(n) or _LOCK.match(n))}
    except OSError:
        return
    for name in sorted(names):
        lock = FolderLock(folder / name)
        with suppress(OSError):
            if lock.try_acquire():
                remove_leftovers(folder, name)
                lock.release()  # and so its stale lock file goes too


def make_parents(folder: Path, shown: Path) -> list[Path]:
    """Create ``folder`` and its missing parents; returns those made, innermost first (to undo)."""
    made = []
    p = folder
    while not os.path.lexists(p) and p != p.parent:
        made.append(p)
        p = p.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise RunError(f"{shown}: a file is in the way") from None
    except OSError as exc:
        raise RunError(f"{shown}: {describe(exc)}") from None
    return made


def remove_empty(made: list[Path]) -> None:
    for d in made:
        with suppress(OSError):
            d.rmdir()


_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux renameat2); False where the system or file system cannot."""
    global _libc
    if not sys.platform.startswith("linux"):
        return False
    try:
        _libc = _libc or ctypes.CDLL(None, use_errno=True)
        renameat2 = _libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EXDEV, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def swap_in(tmp: Path, folder: Path) -> None:
    """Put the finished folder ``tmp`` at ``folder``, then remove the one it replaces."""
    if not os.path.lexists(folder):
        os.rename(tmp, folder)
    elif _exchange(tmp, folder):
        shutil.rmtree(tmp, ignore_errors=True)  # now the old run
    else:  # two renames: a kill between them is undone by remove_leftovers (the old run goes back)
        old = hidden(folder, f"old-{os.getpid()}")
        os.rename(folder, old)
        try:
            os.rename(tmp, folder)
        except OSError:
            os.rename(old, folder)
            raise
        shutil.rmtree(old, ignore_errors=True)


class RunFolder:
    """One run folder being written: locked, built in ``tmp``, swapped in by ``commit``."""

    def __init__(self, folder: Path):
        self.shown = Path(folder)  # as the user gave it, for messages
        self.path = Path(os.path.realpath(folder))
        self.tmp = hidden(self.path, f"tmp-{os.getpid()}")
        self.committed = False
        self._lock = FolderLock(self.path, self.shown)
        self._made: list[Path] = []

    def open(self) -> None:
        with suppress(OSError):
            cwd = Path.cwd()
            if self.path == cwd or self.path in cwd.parents:
                raise RunError(f"{self.shown}: holds the working folder: choose another --out")
        if self.path.parent == self.path:
            raise RunError(f"{self.shown}: not a run folder name")
        self._made = make_parents(self.path.parent, self.shown)
        self._lock.acquire()
        remove_leftovers(self.path.parent, self.path.name)
        check_replaceable(self.path, self.shown)
        try:
            shutil.rmtree(self.tmp, ignore_errors=True)  # an earlier attempt of this process
            self.tmp.mkdir()
        except OSError as exc:
            raise RunError(f"{self.shown}: cannot write: {describe(exc)}") from None

    def commit(self) -> None:
        check_replaceable(self.path, self.shown)  # again: someone may have put files in meanwhile
        try:
            swap_in(self.tmp, self.path)
        except OSError as exc:
            raise RunError(f"{self.shown}: cannot replace the run folder: {describe(exc)}") from None
        self.committed = True

    def close(self) -> None:
        if not self.committed:
            shutil.rmtree(self.tmp, ignore_errors=True)
        self._lock.release()
        if not self.committed:
            remove_empty(self._made)


@contextmanager
def claimed(folders: list[Path]) -> Iterator[list[RunFolder]]:
    """Lock and prepare every folder (all are refused if one is); on exit drop what was not committed."""
    with ExitStack() as stack:
        runs = []
        for folder in folders:
            run = RunFolder(folder)
            stack.callback(run.close)
            run.open()
            runs.append(run)
        yield runs
