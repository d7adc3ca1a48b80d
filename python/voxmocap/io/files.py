"""Files users exchange, read and written safely: atomic writes (a temporary name beside
the target, renamed when complete, so that a reader never sees half a file), reads with a
size limit and errors that name the file, and names that must stay one path component."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def check_plain_name(name: Any, what: str) -> str:
    """`name` if it is one plain path component (not empty, not '.' or '..', no '/' or
    backslash, no control characters, at most 255 bytes), else ValueError naming `what`:
    names in datasets and rigs become folder names, and must not lead outside them."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"{what}: expected a non-empty name, got {name!r}")
    if name in (".", "..") or "/" in name or "\\" in name or any(ord(c) < 0x20 or ord(c) == 0x7F for c in name):
        raise ValueError(f"{what}: {name!r} must be a plain name (no path separators, '..' or control characters)")
    if len(name.encode("utf-8", "surrogatepass")) > 255:
        raise ValueError(f"{what}: {name[:40]!r}... is longer than 255 bytes")
    return name


def read_text_limited(path: str | os.PathLike, max_bytes: int, what: str = "") -> str:
    """The UTF-8 text of `path`; ValueError naming the file for a directory, a file over
    max_bytes (checked before reading) or bytes that are not UTF-8. FileNotFoundError as usual."""
    path = Path(path)
    label = f"{what}: " if what else ""
    if path.is_dir():
        raise ValueError(f"{label}{path} is a directory, not a file")
    size = path.stat().st_size
    if size > max_bytes:
        raise ValueError(f"{label}{path} is {size} bytes, more than the limit of {max_bytes}")
    with open(path, "rb") as f:
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ValueError(f"{label}{path} is more than the limit of {max_bytes} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{label}{path}: not UTF-8 text (byte {e.start})") from None


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Writes data to a temporary file beside `path`, then renames it over `path`."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: str | os.PathLike, data: Any) -> Path:
    return write_text_atomic(path, json.dumps(data, indent=2, sort_keys=True) + "\n")
