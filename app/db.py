"""SQLite persistence: named configurations and runs with their results.

One connection in WAL mode shared under a lock (the server's writes are small
and rare; WAL keeps readers unblocked). The schema is created on open. Every
write commits at once, so a finished run is on disk before it is reported.
"""

from __future__ import annotations

import hashlib
import json
import sqlite3
import threading
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NotRequired, TypedDict

SCHEMA = """
CREATE TABLE IF NOT EXISTS configs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    body TEXT NOT NULL,
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL
);
-- Every push that reached COMMIT, and what became of it (app/unit.py).
CREATE TABLE IF NOT EXISTS pushes (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    config_id INTEGER,
    config_revision INTEGER,
    source TEXT NOT NULL,
    crc32 INTEGER NOT NULL,
    launch TEXT NOT NULL,
    unit TEXT NOT NULL,
    pushed_at TEXT NOT NULL,
    verified_at TEXT,
    verification TEXT,
    void_reason TEXT,
    voided_at TEXT
);
-- What the server last saw of the unit, and which push it holds (one row).
CREATE TABLE IF NOT EXISTS unit_state (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    push_id INTEGER,
    unit TEXT,
    reason TEXT,
    seen_at TEXT
);
CREATE TABLE IF NOT EXISTS studies (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    kind TEXT NOT NULL,
    status TEXT NOT NULL
        CHECK (status IN ('running', 'finished', 'failed', 'aborted', 'cancelled')),
    request TEXT NOT NULL,
    progress REAL NOT NULL DEFAULT 0,
    result TEXT,
    error TEXT,
    created_at TEXT NOT NULL,
    finished_at TEXT
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    status TEXT NOT NULL CHECK (status IN ('running', 'finished', 'failed', 'aborted')),
    request TEXT NOT NULL,
    summary TEXT,
    series TEXT,
    error TEXT,
    created_at TEXT NOT NULL,
    finished_at TEXT
);
"""


# The rows as read (JSON columns decoded): what each getter returns.


class ConfigRow(TypedDict):
    id: int
    name: str
    notes: str
    inputs: dict[str, Any]  # the launch fields as saved
    derived: dict[str, Any] | None  # gamma0 and the block, solved when saved
    revision: int
    created_at: str
    updated_at: str
    etag: str


class PushRow(TypedDict):
    id: int
    config_id: int | None  # None: a one-off launch
    config_revision: int | None
    pushed_revision: int | None
    source: str
    crc32: int
    launch: dict[str, Any]
    unit: dict[str, Any]
    pushed_at: str
    verified_at: str | None
    verification: dict[str, Any] | None
    void_reason: str | None
    voided_at: str | None


class UnitStateRow(TypedDict):
    push_id: int | None
    unit: dict[str, Any] | None
    reason: str | None
    seen_at: str | None


class RunRow(TypedDict):
    id: int
    status: str
    request: dict[str, Any]
    summary: dict[str, Any] | None
    error: str | None
    created_at: str
    finished_at: str | None
    label: str
    notes: str
    series: NotRequired[dict[str, list[Any]] | None]  # only when asked for


class StudyRow(TypedDict):
    id: int
    kind: str
    status: str
    request: dict[str, Any]
    progress: float
    result: dict[str, Any] | None
    error: str | None
    created_at: str
    finished_at: str | None


# Series keys before the one naming of screen, CSV and API (runs stored by an older
# server keep them in the file; they are read under the current names).
_LEGACY_SERIES_KEYS = {
    "x_m": "x_reference",
    "y_m": "y_reference",
    "f": "f_rocket",
    "f_m": "f_reference",
}


def _renamed(series: dict[str, list[Any]]) -> dict[str, list[Any]]:
    return {_LEGACY_SERIES_KEYS.get(key, key): values for key, values in series.items()}


def _row_id(cur: sqlite3.Cursor) -> int:
    """The id an INSERT gave its row (typed int | None: None before any INSERT)."""
    row_id = cur.lastrowid
    assert row_id is not None
    return row_id


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


class NotFound(LookupError):
    pass


class Conflict(ValueError):
    pass


class StaleEdit(Conflict):
    """An edit based on a configuration that has changed since: `current` is it now."""

    def __init__(self, current: ConfigRow) -> None:
        super().__init__(
            f"based_on: configuration {current['id']} ({current['name']}) was changed "
            f"elsewhere at {current['updated_at']} since you read it: reload it, or send "
            f"its etag {current['etag']} to overwrite it"
        )
        self.current = current


class Database:
    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._lock = threading.Lock()
        self._edits = threading.Lock()  # a configuration's check-and-write
        self._conn = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute("PRAGMA journal_mode=WAL")
        self._conn.execute("PRAGMA synchronous=FULL")
        self._conn.executescript(SCHEMA)
        self._migrate()

    def _migrate(self) -> None:
        """Columns added since a database was created (older files keep working)."""
        have = {row["name"] for row in self._conn.execute("PRAGMA table_info(configs)")}
        for column, decl in (("revision", "INTEGER NOT NULL DEFAULT 1"), ("derived", "TEXT")):
            if column not in have:
                self._conn.execute(f"ALTER TABLE configs ADD COLUMN {column} {decl}")
        have = {row["name"] for row in self._conn.execute("PRAGMA table_info(runs)")}
        for column in ("label", "notes"):
            if column not in have:
                self._conn.execute(f"ALTER TABLE runs ADD COLUMN {column} TEXT NOT NULL DEFAULT ''")
        have = {row["name"] for row in self._conn.execute("PRAGMA table_info(pushes)")}
        if "pushed_revision" not in have:  # (null: config_revision, never carried)
            self._conn.execute("ALTER TABLE pushes ADD COLUMN pushed_revision INTEGER")

    def close(self) -> None:
        with self._lock:
            self._conn.close()

    def _run(self, sql: str, args: tuple[Any, ...] = ()) -> sqlite3.Cursor:
        with self._lock:
            return self._conn.execute(sql, args)

    # -- configurations -------------------------------------------------------

    def create_config(self, name: str, body: dict[str, Any], derived: dict[str, Any]) -> ConfigRow:
        now = _now()
        try:
            cur = self._run(
                "INSERT INTO configs (name, body, derived, revision, created_at, updated_at) "
                "VALUES (?, ?, ?, 1, ?, ?)",
                (name, json.dumps(body), json.dumps(derived), now, now),
            )
        except sqlite3.IntegrityError:
            raise Conflict(f"name: a configuration named {name!r} exists already") from None
        return self.get_config(_row_id(cur))

    def list_configs(self) -> list[ConfigRow]:
        rows = self._run("SELECT * FROM configs ORDER BY id").fetchall()
        return [self._config(row) for row in rows]

    def get_config(self, config_id: int) -> ConfigRow:
        row = self._run("SELECT * FROM configs WHERE id = ?", (config_id,)).fetchone()
        if row is None:
            raise NotFound(f"configuration {config_id} does not exist")
        return self._config(row)

    def update_config(
        self,
        config_id: int,
        name: str,
        body: dict[str, Any],
        derived: dict[str, Any],
        based_on: str,
    ) -> tuple[ConfigRow, bool]:
        """(the configuration, whether its launch changed). A new revision only when
        the inputs changed: a rename or new notes leave the pushed set valid.
        `based_on`: the etag the edit was made from; another one is StaleEdit (the
        check and the write are one step: two editors cannot both pass it)."""
        with self._edits:
            old = self.get_config(config_id)
            if old["etag"] != based_on:
                raise StaleEdit(old)
            return self._update_config(config_id, old, name, body, derived)

    def _update_config(
        self,
        config_id: int,
        old: ConfigRow,
        name: str,
        body: dict[str, Any],
        derived: dict[str, Any],
    ) -> tuple[ConfigRow, bool]:
        changed = old["inputs"] != {k: v for k, v in body.items() if k != "notes"}
        if not changed and (old["name"], old["notes"]) == (name, body.get("notes", "")):
            return old, False  # saved again as it was: not even its time changes
        try:
            self._run(  # gamma0 and the block are rewritten only with the inputs
                "UPDATE configs SET name = ?, body = ?, updated_at = ?, revision = revision + ?, "
                "derived = CASE WHEN ? THEN ? ELSE derived END WHERE id = ?",
                (
                    name,
                    json.dumps(body),
                    _now(),
                    int(changed),
                    int(changed),
                    json.dumps(derived),
                    config_id,
                ),
            )
        except sqlite3.IntegrityError:
            raise Conflict(f"name: a configuration named {name!r} exists already") from None
        return self.get_config(config_id), changed

    def get_config_or_none(self, config_id: int) -> ConfigRow | None:
        try:
            return self.get_config(config_id)
        except NotFound:
            return None

    def set_config_inputs(self, config_id: int, inputs: dict[str, Any]) -> None:
        """The inputs stated in full (an earlier version's, with a later field's default):
        no new revision, the same launch."""
        body = {**inputs, "notes": self.get_config(config_id)["notes"]}
        self._run("UPDATE configs SET body = ? WHERE id = ?", (json.dumps(body), config_id))

    def set_config_derived(self, config_id: int, derived: dict[str, Any]) -> None:
        self._run("UPDATE configs SET derived = ? WHERE id = ?", (json.dumps(derived), config_id))

    def delete_config(self, config_id: int) -> None:
        if self._run("DELETE FROM configs WHERE id = ?", (config_id,)).rowcount == 0:
            raise NotFound(f"configuration {config_id} does not exist")

    @staticmethod
    def _config(row: sqlite3.Row) -> ConfigRow:
        body = json.loads(row["body"])
        return {
            "id": row["id"],
            "name": row["name"],
            "notes": body.pop("notes", ""),
            "inputs": body,
            "derived": json.loads(row["derived"]) if row["derived"] else None,
            "revision": row["revision"],
            "created_at": row["created_at"],
            "updated_at": row["updated_at"],
            "etag": _etag(row),
        }

    # -- pushes and the unit's state (app/unit.py) -----------------------------

    def add_push(self, record: dict[str, Any]) -> int:
        cur = self._run(
            "INSERT INTO pushes (config_id, config_revision, pushed_revision, source, crc32, "
            "launch, unit, pushed_at, verified_at, verification) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                record["config_id"],
                record["config_revision"],
                record.get("pushed_revision"),
                record["source"],
                record["crc32"],
                json.dumps(record["launch"]),
                json.dumps(record["unit"]),
                _now(),
                record.get("verified_at"),
                json.dumps(record.get("verification")),
            ),
        )
        return _row_id(cur)

    def get_push(self, push_id: int) -> PushRow | None:
        row = self._run("SELECT * FROM pushes WHERE id = ?", (push_id,)).fetchone()
        return None if row is None else self._push(row)

    def known_push(self, push_id: int) -> PushRow:
        """A push by an id this database gave (a push is never deleted, only voided)."""
        push = self.get_push(push_id)
        if push is None:
            raise NotFound(f"push {push_id} does not exist")
        return push

    def latest_push(self, config_id: int, revision: int) -> PushRow | None:
        row = self._run(
            "SELECT * FROM pushes WHERE config_id = ? AND config_revision = ? "
            "ORDER BY id DESC LIMIT 1",
            (config_id, revision),
        ).fetchone()
        return None if row is None else self._push(row)

    def last_lost_verification(self) -> PushRow | None:
        """The push whose verification stopped being true most recently (voided after
        it was verified), or None. A push replaced by its own bit-identical restore (after
        a HIL run or the self-test) lost nothing: the verification went on with the set."""
        row = self._run(
            "SELECT * FROM pushes AS p WHERE verified_at IS NOT NULL AND void_reason IS NOT NULL "
            "AND NOT EXISTS (SELECT 1 FROM pushes AS later WHERE later.id > p.id "
            "AND later.crc32 = p.crc32 AND later.verified_at = p.verified_at) "
            "ORDER BY voided_at DESC, id DESC LIMIT 1"
        ).fetchone()
        return None if row is None else self._push(row)

    def verify_push(self, push_id: int, verification: dict[str, Any], unit: dict[str, Any]) -> None:
        self._run(
            "UPDATE pushes SET verified_at = ?, verification = ?, unit = ?, void_reason = NULL, "
            "voided_at = NULL WHERE id = ?",
            (_now(), json.dumps(verification), json.dumps(unit), push_id),
        )

    def record_failed_verification(self, push_id: int, verification: dict[str, Any]) -> None:
        self._run(
            "UPDATE pushes SET verified_at = NULL, verification = ? WHERE id = ?",
            (json.dumps(verification), push_id),
        )

    def carry_pushes(self, config_id: int, from_revision: int, to_revision: int, crc32: int) -> int:
        """The live pushes of a configuration's revision that wrote block `crc32`
        describe its new revision too (an edit that left the block as it was); returns
        how many. Each keeps the revision it was pushed from (`pushed_revision`)."""
        return self._run(
            "UPDATE pushes SET pushed_revision = COALESCE(pushed_revision, config_revision), "
            "config_revision = ? WHERE config_id = ? AND config_revision = ? AND crc32 = ? "
            "AND void_reason IS NULL",
            (to_revision, config_id, from_revision, crc32),
        ).rowcount

    def void_pushes(
        self, reason: str, *, push_id: int | None = None, config_id: int | None = None
    ) -> int:
        """Void one push, or every live push of a configuration; returns how many."""
        where, arg = ("id = ?", push_id) if push_id is not None else ("config_id = ?", config_id)
        return self._run(
            f"UPDATE pushes SET void_reason = ?, voided_at = ? WHERE {where} "
            "AND void_reason IS NULL",
            (reason, _now(), arg),
        ).rowcount

    @staticmethod
    def _push(row: sqlite3.Row) -> PushRow:
        return {
            "id": row["id"],
            "config_id": row["config_id"],
            "config_revision": row["config_revision"],
            "pushed_revision": row["pushed_revision"] or row["config_revision"],
            "source": row["source"],
            "crc32": row["crc32"],
            "launch": json.loads(row["launch"]),
            "unit": json.loads(row["unit"]),
            "pushed_at": row["pushed_at"],
            "verified_at": row["verified_at"],
            "verification": json.loads(row["verification"]) if row["verification"] else None,
            "void_reason": row["void_reason"],
            "voided_at": row["voided_at"],
        }

    def unit_state(self) -> UnitStateRow:
        row = self._run("SELECT * FROM unit_state WHERE id = 1").fetchone()
        if row is None:
            return {"push_id": None, "unit": None, "reason": None, "seen_at": None}
        return {
            "push_id": row["push_id"],
            "unit": json.loads(row["unit"]) if row["unit"] else None,
            "reason": row["reason"],
            "seen_at": row["seen_at"],
        }

    def set_unit_state(
        self, push_id: int | None, unit: dict[str, Any] | None, reason: str | None
    ) -> None:
        self._run(
            "INSERT INTO unit_state (id, push_id, unit, reason, seen_at) VALUES (1, ?, ?, ?, ?) "
            "ON CONFLICT (id) DO UPDATE SET push_id = excluded.push_id, unit = excluded.unit, "
            "reason = excluded.reason, seen_at = excluded.seen_at",
            (push_id, json.dumps(unit) if unit else None, reason, _now()),
        )

    # -- runs -----------------------------------------------------------------

    def create_run(self, request: dict[str, Any]) -> int:
        cur = self._run(
            "INSERT INTO runs (status, request, created_at) VALUES ('running', ?, ?)",
            (json.dumps(request), _now()),
        )
        return _row_id(cur)

    def finish_run(
        self, run_id: int, summary: dict[str, Any], series: dict[str, list[Any]]
    ) -> None:
        self._run(
            "UPDATE runs SET status = 'finished', summary = ?, series = ?, finished_at = ? "
            "WHERE id = ? AND status = 'running'",
            (json.dumps(summary), json.dumps(series), _now(), run_id),
        )

    def annotate_run(self, run_id: int, changes: dict[str, str]) -> RunRow:
        """Set a run's label and/or notes: the only columns of a run that change
        after it (its request, summary and series stay as flown)."""
        columns = [c for c in ("label", "notes") if c in changes]
        with self._lock:
            cur = self._conn.execute(
                f"UPDATE runs SET {', '.join(f'{c} = ?' for c in columns)} WHERE id = ?",
                (*(changes[c] for c in columns), run_id),
            )
        if cur.rowcount == 0:
            raise NotFound(f"run {run_id} does not exist")
        return self.get_run(run_id, series=False)

    def fail_run(self, run_id: int, error: str) -> None:
        self._run(
            "UPDATE runs SET status = 'failed', error = ?, finished_at = ? "
            "WHERE id = ? AND status = 'running'",
            (error, _now(), run_id),
        )

    def abort_interrupted_runs(self) -> int:
        """Runs and studies still 'running' at start-up were cut off by a stop."""
        count = 0
        for table, what in (("runs", "run"), ("studies", "study")):
            cur = self._run(
                f"UPDATE {table} SET status = 'aborted', "
                f"error = 'the server stopped during the {what}', finished_at = ? "
                "WHERE status = 'running'",
                (_now(),),
            )
            count += cur.rowcount
        return count

    def list_runs(self, limit: int = 50, before_id: int | None = None) -> list[RunRow]:
        """The newest `limit` runs (before `before_id`, for the next page), newest first."""
        rows = self._run(
            "SELECT id, status, request, summary, error, created_at, finished_at, label, notes "
            "FROM runs WHERE id < ? ORDER BY id DESC LIMIT ?",
            (before_id or 2**63 - 1, limit),
        ).fetchall()
        return [self._run_row(row, series=False) for row in rows]

    def get_run(self, run_id: int, series: bool = True) -> RunRow:
        row = self._run("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        if row is None:
            raise NotFound(f"run {run_id} does not exist")
        return self._run_row(row, series=series)

    @staticmethod
    def _run_row(row: sqlite3.Row, series: bool) -> RunRow:
        out: RunRow = {
            "id": row["id"],
            "status": row["status"],
            "request": json.loads(row["request"]),
            "summary": json.loads(row["summary"]) if row["summary"] else None,
            "error": row["error"],
            "created_at": row["created_at"],
            "finished_at": row["finished_at"],
            "label": row["label"],
            "notes": row["notes"],
        }
        if series:
            out["series"] = _renamed(json.loads(row["series"])) if row["series"] else None
        return out

    # -- studies (Monte Carlo, tuning) ----------------------------------------

    def create_study(self, kind: str, request: dict[str, Any]) -> int:
        cur = self._run(
            "INSERT INTO studies (kind, status, request, created_at) VALUES (?, 'running', ?, ?)",
            (kind, json.dumps(request), _now()),
        )
        return _row_id(cur)

    def study_progress(self, study_id: int, progress: float) -> None:
        self._run(
            "UPDATE studies SET progress = ? WHERE id = ? AND status = 'running'",
            (progress, study_id),
        )

    def end_study(
        self,
        study_id: int,
        status: str,
        result: dict[str, Any] | None = None,
        error: str | None = None,
    ) -> None:
        self._run(
            "UPDATE studies SET status = ?, result = ?, error = ?, finished_at = ?, "
            "progress = CASE WHEN ? = 'finished' THEN 1 ELSE progress END "
            "WHERE id = ? AND status = 'running'",
            (status, json.dumps(result) if result else None, error, _now(), status, study_id),
        )

    def get_study(self, study_id: int, *, kind: str) -> StudyRow:
        row = self._run(
            "SELECT * FROM studies WHERE id = ? AND kind = ?", (study_id, kind)
        ).fetchone()
        if row is None:
            what = "study" if kind == "montecarlo" else f"{kind} study"
            other = self._run("SELECT kind FROM studies WHERE id = ?", (study_id,)).fetchone()
            elsewhere = f" (study {study_id} is a {other['kind']} study)" if other else ""
            raise NotFound(f"{what} {study_id} does not exist{elsewhere}")
        return self._study(row)

    def list_studies(
        self, limit: int = 50, before_id: int | None = None, *, kind: str
    ) -> list[StudyRow]:
        rows = self._run(
            "SELECT * FROM studies WHERE id < ? AND kind = ? ORDER BY id DESC LIMIT ?",
            (before_id or 2**63 - 1, kind, limit),
        ).fetchall()
        return [self._study(row) for row in rows]

    @staticmethod
    def _study(row: sqlite3.Row) -> StudyRow:
        return {
            "id": row["id"],
            "kind": row["kind"],
            "status": row["status"],
            "request": json.loads(row["request"]),
            "progress": row["progress"],
            "result": json.loads(row["result"]) if row["result"] else None,
            "error": row["error"],
            "created_at": row["created_at"],
            "finished_at": row["finished_at"],
        }


def _etag(row: sqlite3.Row) -> str:
    """The stored configuration's version: any write of it changes it (its time too,
    so an edit and its undo are two versions)."""
    stored = json.dumps([row["name"], row["body"], row["revision"], row["updated_at"]])
    return hashlib.sha256(stored.encode()).hexdigest()[:16]
