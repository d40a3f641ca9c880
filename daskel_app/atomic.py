"""Saving without damage: write a temporary file beside the target, then rename.

A crash or a failed write at any point leaves either the old file or the new
one on disk, never a mixture (docs/reliability.md).

Temporary files are named `.{target name}.{pid}.{random}.tmp`, in the
target's folder. A process killed mid-save (SIGKILL, a power cut) leaves its
temporary file behind: at most one per save that was under way. The next
save of the same target removes those left by processes that no longer run,
so they do not pile up. No reader ever opens them: they are hidden, and their
names end in `.tmp`, which no DASKEL format uses.
"""

from __future__ import annotations

import os
import re
import secrets
from os import PathLike
from pathlib import Path

TEMP_SUFFIX = ".tmp"


def write_text_atomic(path: str | PathLike[str], text: str, *, encoding: str = "utf-8") -> None:
    """Write `text` to `path` atomically (fsync, then os.replace)."""
    write_bytes_atomic(path, text.encode(encoding))


def write_bytes_atomic(path: str | PathLike[str], data: bytes) -> None:
    """Write `data` to `path` atomically (fsync, then os.replace)."""
    target = Path(path)
    remove_stale_temporaries(target)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(6)}{TEMP_SUFFIX}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as e:  # (a missing folder, no permission): name the file asked for
        raise type(e)(e.errno, e.strerror, str(target)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        if target.exists():
            os.chmod(tmp, target.stat().st_mode & 0o777)
        else:
            os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(target.parent)


def temporaries_of(target: str | PathLike[str]) -> list[Path]:
    """The temporary files of saves of `target` (finished or not) in its folder."""
    target = Path(target)
    pattern = re.compile(rf"^\.{re.escape(target.name)}\.(\d+)\.[0-9a-f]+{re.escape(TEMP_SUFFIX)}$")
    try:
        names = os.listdir(target.parent)
    except OSError:
        return []
    return [target.parent / n for n in names if pattern.match(n)]


def remove_stale_temporaries(target: str | PathLike[str]) -> int:
    """Remove the temporary files that killed saves of `target` left behind
    (those whose writing process no longer runs). Returns how many went."""
    removed = 0
    for tmp in temporaries_of(target):
        pid = int(tmp.name.rsplit(".", 3)[-3])
        if pid == os.getpid() or _running(pid):
            continue  # a save under way (ours in another thread, or another process's)
        try:
            tmp.unlink()
            removed += 1
        except OSError:
            pass
    return removed


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True  # it exists (another user's) or we cannot tell: keep its file
    return True


def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
