"""The one study engine: config files, the SQLite run store, phases of cases on an executor.

The benchmark (:mod:`easdst.bench.runner`), the swarm study and the navigation study
(:mod:`easdst.bench.studies`) all run through these pieces, so they share one behaviour:

* **Configs**: a TOML file read by :func:`load_config_file` into a pydantic model (unknown keys
  refused, every value checked); a bad file ends with one line naming the file, the field and
  the fix (:class:`ConfigError`, exit status 2), never a traceback.
* **Store**: :class:`RunStore`, one SQLite file in WAL mode with ``synchronous=FULL``; the
  config's text and digest in ``meta`` (a store refuses to be resumed by another config); every
  finished case is one row written in its own ``BEGIN IMMEDIATE`` transaction, so a SIGKILL at
  any moment loses no committed row and the primary key makes a duplicate impossible;
  ``--resume`` skips the keys already stored and retries ``error`` rows. A writer holds an
  exclusive ``flock`` on the store file for its whole life, so a second ``easdst bench`` on the
  same store is refused with one line (not an ``IntegrityError`` race); the WAL is checkpointed
  after each phase and on close, so the store file alone is complete. Readers
  (:meth:`RunStore.open`: reports) open it read-only and never change it; a file that is not
  an easdst store (a text file, someone else's SQLite) is refused before SQLite touches it.
* **Phases**: :func:`run_phase` submits every case not yet stored to an executor
  (:func:`easdst.bench.executor.make_executor`: in-process, a local Dask cluster or an existing
  one), writes each row as it finishes, advances one progress bar
  (:class:`easdst.bench.progress.BenchProgress`) and returns the phase's rows (resumed ones
  included), so a later phase can depend on an earlier one.

A study supplies only its config model, its cases (each with a key that names it for good) and
a row function: a picklable top-level function of the case that returns a JSON-able dict.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import sqlite3
import tomllib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from easdst.bench.executor import Executor
from easdst.errors import EasdstError, from_validation_error


class ConfigError(EasdstError):
    """A malformed study or benchmark configuration."""


class StoreError(EasdstError):
    """A results store that cannot be used as asked (wrong config, not a store, ...)."""


M = TypeVar("M", bound=BaseModel)


# ----------------------------------------------------------------------------- configs
def read_toml(path: str | Path) -> tuple[dict[str, Any], str]:
    """The parsed TOML of ``path`` and its text; unreadable files are a :class:`ConfigError`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", file=str(p), fix="check the path") from None
    except IsADirectoryError:
        raise ConfigError("is a directory", file=str(p), fix="pass a TOML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read the file ({exc})", file=str(p)) from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML ({exc})", file=str(p)) from None


def validate_config(
    data: dict[str, Any], model: type[M], file: str | None = None, *, prefix: str = ""
) -> M:
    """``data`` as a ``model``, or a one-line :class:`ConfigError` naming the field (under
    ``prefix`` when ``data`` is a part of the file, e.g. ``instances[0]``)."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = from_validation_error(exc, file, ConfigError, default_fix="see the config's README")
        if prefix:
            inner = "" if err.field in (None, "(root)") else str(err.field)
            field = prefix + ("" if not inner else inner if inner[0] == "[" else "." + inner)
            err = ConfigError(err.detail, file=file, field=field, fix=err.fix)
        raise err from None
    except ConfigError as exc:  # raised by a model validator that names its own field
        exc.file = exc.file or file
        raise ConfigError(exc.detail, file=exc.file, field=exc.field, fix=exc.fix) from None


def load_config_file(path: str | Path, model: type[M]) -> tuple[M, str]:
    """Read and validate a TOML config: the model and the file's text (stored in ``meta``)."""
    data, text = read_toml(path)
    return validate_config(data, model, str(path)), text


def model_digest(config: BaseModel) -> str:
    """A short hash of a validated config: what a run store is tied to."""
    text = json.dumps(config.model_dump(mode="json"), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ----------------------------------------------------------------------------- the store
_SQLITE_HEADER = b"SQLite format 3\x00"


def _check_store_file(path: Path, *, must_exist: bool) -> None:
    """Refuse a path that is no store before SQLite touches it: a directory, a missing file
    (for reading), or a non-empty file without the SQLite header (a text file, a JSON file)."""
    if path.is_dir():
        raise StoreError("is a directory, not a results store", file=str(path))
    if not path.exists():
        if must_exist:
            raise StoreError("no such results store", file=str(path), fix="check the path")
        return
    try:
        with path.open("rb") as fh:
            head = fh.read(len(_SQLITE_HEADER))
    except OSError as exc:
        raise StoreError(f"cannot read the store ({exc.strerror or exc})", file=str(path)) from None
    if head and head != _SQLITE_HEADER:
        raise StoreError(
            "not an SQLite file, so not a results store",
            file=str(path),
            fix="pass a store written by easdst, or -o a new path",
        )
    if not head and must_exist:
        raise StoreError("an empty file, not a results store", file=str(path))


def _take_lock(path: Path) -> int:
    """An exclusive ``flock`` on the store file, held while this process writes: a second
    writer is refused at once (one clear message) instead of racing the first. The kernel drops
    the lock when the process dies, so a SIGKILL never leaves a stale lock."""
    import fcntl

    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise StoreError(
            "the results store is in use by another easdst process (one writer at a time)",
            file=str(path),
            fix="wait for it to finish (then --resume), or -o another store",
        ) from None
    return fd


def encode_value(value: Any) -> Any:
    """A SQLite value: dicts and lists as JSON, numpy scalars as Python numbers."""
    if isinstance(value, dict | list | tuple):
        return json.dumps(value, default=_json_default)
    if hasattr(value, "item") and not isinstance(value, str | bytes):
        return value.item()
    return value


def _json_default(obj: Any) -> Any:
    if hasattr(obj, "item"):
        return obj.item()
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"not JSON serialisable: {type(obj)}")


class RunStore:
    """An SQLite run store. Open it with :meth:`create`, :meth:`resume` or :meth:`open`.

    ``SCHEMA`` (a subclass's tables besides ``meta``) and ``JSON_COLUMNS`` (columns decoded
    from JSON when read) say what a study stores; ``KIND`` is written into ``meta`` so that a
    store of one study is not mistaken for another's.
    """

    KIND = "runs"
    SCHEMA = ""
    JSON_COLUMNS: frozenset[str] = frozenset()

    def __init__(
        self, path: str | Path, *, must_exist: bool = False, readonly: bool = False
    ) -> None:
        self.path = Path(path)
        self.readonly = readonly
        self._lock_fd: int | None = None
        _check_store_file(self.path, must_exist=must_exist or readonly)
        if readonly:
            self.conn = self._connect_readonly()
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock_fd = _take_lock(self.path)
        try:
            self.conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
            self._refuse_foreign()
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=FULL")
            self.conn.executescript(
                "CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);" + self.SCHEMA
            )
        except sqlite3.DatabaseError as exc:
            self._release()
            raise StoreError(f"not a results store ({exc})", file=str(self.path)) from None
        except StoreError:
            self._release()
            raise

    def _tables(self) -> set[str]:
        rows = self.conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
        return {r[0] for r in rows}

    def _refuse_foreign(self) -> None:
        """An SQLite file with tables but no easdst ``meta`` is someone else's: never touch it."""
        tables = self._tables()
        if tables and "meta" not in tables:
            self.conn.close()
            raise StoreError(
                "an SQLite file that is not an easdst results store",
                file=str(self.path),
                fix="pass a store written by easdst, or -o a new path",
            )

    def _connect_readonly(self) -> sqlite3.Connection:
        """Open for reading only (``mode=ro``): a report never writes into its input."""
        from urllib.parse import quote

        uri = f"file:{quote(str(self.path.resolve()))}?mode=ro"
        try:
            conn = sqlite3.connect(uri, uri=True, timeout=30.0, isolation_level=None)
            self.conn = conn
            tables = self._tables()
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"not a results store ({exc})", file=str(self.path)) from None
        needed = {"meta", *re.findall(r"CREATE TABLE IF NOT EXISTS (\w+)", self.SCHEMA)}
        if not needed <= tables:
            conn.close()
            raise StoreError(
                f"not a {self.KIND} results store (no table {sorted(needed - tables)[0]})",
                file=str(self.path),
                fix="pass the file the study wrote",
            )
        return conn

    def _release(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # after the connection: closing an fd drops POSIX locks
            self._lock_fd = None

    def checkpoint(self) -> None:
        """Move every committed row from the ``-wal`` file into the store (after each phase),
        so that a copy of the store file alone is complete."""
        if not self.readonly:
            self.conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")

    # --------------------------------------------------------------- opening
    @classmethod
    def create(cls, path: str | Path, config_hash: str, meta: dict[str, str]):  # noqa: ANN206
        """A new store for a config; refuses a store that already holds results."""
        store = cls(path)
        if store.holds_results():
            store.close()
            raise StoreError(
                "results store exists already",
                file=str(path),
                fix="pass --resume to continue it, or -o a new path",
            )
        store.set_meta({**meta, "config_hash": config_hash})
        return store

    @classmethod
    def resume(cls, path: str | Path, config_hash: str, meta: dict[str, str]):  # noqa: ANN206
        """An existing store of the same config (or a new one if the file does not exist)."""
        store = cls(path)
        stored = store.meta().get("config_hash")
        if stored and stored != config_hash:
            store.close()
            raise StoreError(
                f"results store was made by a different config (hash {stored}, "
                f"this config {config_hash})",
                file=str(path),
                fix="resume with the config that made it, or -o a new path",
            )
        if not stored:
            store.set_meta({**meta, "config_hash": config_hash})
        else:
            store.set_meta({"resumed_with": meta.get("command", "")})
        return store

    @classmethod
    def open(cls, path: str | Path):  # noqa: ANN206
        """An existing store, for reading (reports): opened read-only, never changed."""
        store = cls(path, readonly=True)
        if not store.meta().get("config_hash"):
            store.close()
            raise StoreError(
                f"not a {cls.KIND} results store (no config hash)",
                file=str(path),
                fix="pass the file the study wrote",
            )
        return store

    def holds_results(self) -> bool:
        return self.count("runs") > 0

    def close(self) -> None:
        try:
            if not self.readonly:
                self.checkpoint()
        except sqlite3.Error:
            pass
        finally:
            self.conn.close()
            self._release()

    def __enter__(self):  # noqa: ANN204
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --------------------------------------------------------------- meta
    def set_meta(self, values: dict[str, str]) -> None:
        with self.conn:
            self.conn.execute("BEGIN")
            self.conn.executemany(
                "INSERT OR REPLACE INTO meta(key, value) VALUES (?, ?)",
                [(k, str(v)) for k, v in values.items()],
            )

    def meta(self) -> dict[str, str]:
        return dict(self.conn.execute("SELECT key, value FROM meta").fetchall())

    # --------------------------------------------------------------- rows
    def insert(self, table: str, data: dict[str, Any], *, retry_key: str | None = None) -> None:
        """Write one row in its own transaction. With ``retry_key`` (the value of the row's
        ``key`` column) an ``error`` row of that key is replaced; a finished row never is."""
        cols = list(data)
        placeholders = ", ".join("?" * len(cols))
        values = [encode_value(data[c]) for c in cols]
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            if retry_key is not None:
                self.conn.execute(
                    f"DELETE FROM {table} WHERE key = ? AND status = 'error'", (retry_key,)
                )
            self.conn.execute(
                f"INSERT INTO {table}({', '.join(cols)}) VALUES ({placeholders})", values
            )

    def upsert(self, table: str, data: dict[str, Any]) -> None:
        """Insert or replace one row in its own transaction."""
        cols = list(data)
        with self.conn:
            self.conn.execute("BEGIN IMMEDIATE")
            self.conn.execute(
                f"INSERT OR REPLACE INTO {table}({', '.join(cols)}) "
                f"VALUES ({', '.join('?' * len(cols))})",
                [encode_value(data[c]) for c in cols],
            )

    def done_keys(self, table: str = "runs") -> set[str]:
        """Keys of finished rows (``error`` rows excluded: they are retried)."""
        rows = self.conn.execute(f"SELECT key FROM {table} WHERE status != 'error'").fetchall()
        return {r[0] for r in rows}

    def count(self, table: str) -> int:
        return int(self.conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])

    def select(self, sql: str, args: Iterable[Any] = ()) -> list[dict[str, Any]]:
        cur = self.conn.execute(sql, tuple(args))
        names = [d[0] for d in cur.description]
        out = []
        for values in cur.fetchall():
            row = dict(zip(names, values, strict=True))
            for key in self.JSON_COLUMNS & set(row):
                if row[key] is not None:
                    row[key] = json.loads(row[key])
            out.append(row)
        return out


class StudyStore(RunStore):
    """The run store of a study whose rows are free-form dicts (swarm, navigation).

    ``runs``: ``key`` (the case's key, primary), ``phase`` (``reference``, ``run``, ...),
    ``status`` (``ok`` or ``error``), ``data`` (the row as JSON), ``config_hash``, ``worker``.
    """

    KIND = "study"
    SCHEMA = """
    CREATE TABLE IF NOT EXISTS runs (
        key TEXT PRIMARY KEY, phase TEXT, status TEXT, config_hash TEXT, worker TEXT, data TEXT
    );
    """
    JSON_COLUMNS = frozenset({"data"})

    def _config_hash(self) -> str | None:
        """The store's config hash, read from ``meta`` once (it is set before any row)."""
        if getattr(self, "_hash", None) is None:
            self._hash = self.meta().get("config_hash")
        return self._hash

    def put(self, key: str, phase: str, data: dict[str, Any], *, status: str = "ok") -> None:
        row = {
            "key": key,
            "phase": phase,
            "status": status,
            "config_hash": self._config_hash(),
            "worker": data.get("worker") if isinstance(data, dict) else None,
            "data": data,
        }
        self.insert("runs", row, retry_key=key)

    def rows(self, phase: str | None = None) -> list[dict[str, Any]]:
        """The stored rows (``data`` decoded), in the order they were written."""
        where, args = ("WHERE phase = ? AND status != 'error'", (phase,)) if phase else ("", ())
        return [
            r["data"] for r in self.select(f"SELECT data FROM runs {where} ORDER BY rowid", args)
        ]

    def errors(self) -> list[dict[str, Any]]:
        return self.select("SELECT key, phase, data FROM runs WHERE status = 'error'")


# ----------------------------------------------------------------------------- phases
def _call(fn: Callable[[Any], dict[str, Any]], key: str, case: Any) -> tuple[str, dict, str]:
    """Run one case on a worker: ``(key, row, status)``; an exception becomes an error row."""
    import traceback

    try:
        return key, fn(case), "ok"
    except EasdstError as exc:
        return key, {"message": exc.one_line()}, "error"
    except Exception:  # a bug in a case: stored, reported, retried on resume
        return key, {"message": traceback.format_exc()[-2000:]}, "error"


def run_phase(
    store: StudyStore,
    executor: Executor,
    phase: str,
    cases: list[tuple[str, Any]],
    fn: Callable[[Any], dict[str, Any]],
    progress: Any = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the cases of one phase that the store does not hold yet; return all its rows.

    ``cases`` are ``(key, case)`` pairs with unique keys; ``fn(case)`` returns the row (a
    JSON-able dict) and runs on the executor, so it must be a picklable top-level function.
    """
    keys = [k for k, _ in cases]
    if len(set(keys)) != len(keys):
        dupes = sorted({k for k in keys if keys.count(k) > 1})
        raise ConfigError(f"cases of phase {phase} repeat keys: {', '.join(dupes[:5])}")
    done = store.done_keys()
    pending = [(k, c) for k, c in cases if k not in done]
    if progress is not None:
        progress.start_phase(
            phase, len(cases), done=len(cases) - len(pending), failed_label="failed"
        )
    handles = [executor.submit(_call, fn, key, case) for key, case in pending]
    for key, row, status in executor.as_completed(handles):
        store.put(key, phase, row, status=status)
        if on_row is not None and status == "ok":
            on_row(row)
        if progress is not None:
            progress.advance(phase, failed=status == "error")
    store.checkpoint()
    finished = {
        r["key"]: r["data"]
        for r in store.select("SELECT key, data FROM runs WHERE status != 'error'")
    }
    return [finished[k] for k in keys if k in finished]
