"""Reading user files and checking user sizes, with one-line errors (issue 16).

Every loader of a user file (instances, solutions, warm starts, configs, swarm instances)
reads it through :func:`read_text` / :func:`read_json_object`, so a directory, a missing file,
a symlink loop, non-UTF-8 bytes, malformed JSON or JSON of the wrong shape (a list where an
object is expected) is one :class:`~easdst.errors.EasdstError` naming the file, never a
traceback.

Sizes a user asks for (an instance with 500k tasks, a population of 10^9) are checked against
the machine's memory before anything is allocated (:func:`check_memory`): the message states
the estimated size and the limit, which is half the physical memory (``EASDST_MEMORY_LIMIT_GB``
overrides it), since several processes share a machine.

Output paths are checked before any work (:func:`check_output_file`): not a directory, and
for images an extension matplotlib can write.
"""

from __future__ import annotations

import errno
import json
import math
import os
from pathlib import Path
from typing import Any

from easdst.errors import EasdstError

IMAGE_FORMATS = ("png", "svg", "pdf", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def read_text(path: str | os.PathLike[str], cls: type[EasdstError] = EasdstError) -> str:
    """The UTF-8 text of a file, or ``cls`` naming the file and what is wrong with it."""
    file = str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise cls("file not found", file=file, fix="check the path") from None
    except IsADirectoryError:
        raise cls("is a directory, not a file", file=file, fix="pass a file") from None
    except UnicodeDecodeError as exc:
        raise cls(
            f"not UTF-8 text (byte {exc.start}: {exc.reason})",
            file=file,
            fix="save the file as UTF-8",
        ) from None
    except OSError as exc:
        reason = "a symlink loop" if exc.errno == errno.ELOOP else (exc.strerror or str(exc))
        raise cls(f"cannot read the file ({reason})", file=file) from None


def parse_json(text: str, file: str, cls: type[EasdstError] = EasdstError) -> Any:
    """Decode JSON. ``NaN`` and ``Infinity`` (which Python's json reads) are left to the
    file's pydantic model to refuse, so that the error names the field."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise cls(
            f"malformed JSON: {exc.msg}",
            file=file,
            field=f"line {exc.lineno} column {exc.colno}",
            fix="fix the JSON syntax",
        ) from None
    except RecursionError:
        raise cls("JSON nested too deeply", file=file, fix="fix the JSON") from None


def read_json_object(
    path: str | os.PathLike[str], cls: type[EasdstError] = EasdstError, what: str = "file"
) -> dict[str, Any]:
    """A file holding one JSON object (``what`` names the kind of file in the message)."""
    file = str(path)
    data = parse_json(read_text(path, cls), file, cls)
    if not isinstance(data, dict):
        raise cls(
            f"a {what} holds one JSON object, not a JSON {type(data).__name__}",
            file=file,
            field="(root)",
        )
    return data


def checked_text(value: str, where: str, cls: type[EasdstError] = EasdstError) -> str:
    """``value`` if it can be written as UTF-8 (a lone surrogate cannot be printed)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise cls(
            f"{value.encode('utf-8', 'backslashreplace').decode()!s} holds a lone surrogate, "
            "which is not text",
            field=where,
            fix="use plain Unicode text",
        ) from None
    return value


def check_name(value: str, where: str, cls: type[EasdstError] = EasdstError) -> str:
    """A name used as a folder or file name: non-empty, no path separator, not ``.``/``..``."""
    checked_text(value, where, cls)
    if not value or value in (".", "..") or any(c in value for c in "/\\\0"):
        raise cls(
            f"{value!r} is not a plain name (it becomes a folder name)",
            field=where,
            fix="use letters, digits, '-', '_' and '.', without path separators",
        )
    return value


# ----------------------------------------------------------------------------- memory
def memory_limit_bytes() -> int:
    """Half the machine's physical memory (or ``EASDST_MEMORY_LIMIT_GB`` GiB)."""
    override = os.environ.get("EASDST_MEMORY_LIMIT_GB")
    if override:
        return int(float(override) * 2**30)
    try:
        total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        total = 16 * 2**30
    return int(total) // 2


def format_bytes(n: float) -> str:
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1024:.3g} KiB"


def check_memory(
    nbytes: float, what: str, cls: type[EasdstError] = EasdstError, **where: Any
) -> None:
    """Refuse a request whose estimated memory ``nbytes`` exceeds :func:`memory_limit_bytes`."""
    limit = memory_limit_bytes()
    if not math.isfinite(nbytes) or nbytes > limit:
        raise cls(
            f"{what} needs about {format_bytes(nbytes)} of memory, more than the limit of "
            f"{format_bytes(limit)} (half of this machine's memory)",
            **where,
        )


# ----------------------------------------------------------------------------- outputs
def check_output_file(
    path: str | os.PathLike[str], flag: str = "-o", *, image: bool = False
) -> Path:
    """An output path that can be written: not a directory; an image with a known extension."""
    p = Path(path)
    checked_text(str(p), flag)
    if p.is_dir():
        raise EasdstError("is a directory", file=str(p), field=flag, fix="name a file to write")
    if image:
        ext = p.suffix.lower().lstrip(".")
        if ext not in IMAGE_FORMATS:
            raise EasdstError(
                f"unknown image format {p.suffix or '(no extension)'!r}",
                file=str(p),
                field=flag,
                fix="end the name with " + ", ".join(f".{e}" for e in IMAGE_FORMATS[:4]),
            )
    if p.parent.exists() and not p.parent.is_dir():
        raise EasdstError("its folder is a file", file=str(p), field=flag)
    return p


# ----------------------------------------------------------------------------- digests
def file_sha256(path: str | os.PathLike[str]) -> str:
    """The SHA-256 of a file's bytes."""
    import hashlib

    h = hashlib.sha256()
    with Path(path).open("rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _digest_path(path: str | os.PathLike[str]) -> Path:
    return Path(str(path) + ".sha256")


def record_digest(path: str | os.PathLike[str]) -> None:
    """Write ``PATH.sha256`` beside a file this process just saved (see :func:`digest_matches`)."""
    _digest_path(path).write_text(file_sha256(path) + "\n", encoding="ascii")


def digest_matches(path: str | os.PathLike[str]) -> bool:
    """True only if ``path`` has the digest recorded when easdst saved it: a file that must not
    be trusted otherwise (a pickle, e.g. a Stable-Baselines3 zip) is loaded only then."""
    try:
        recorded = _digest_path(path).read_text(encoding="ascii").strip()
        return recorded == file_sha256(path)
    except (OSError, UnicodeDecodeError):
        return False
