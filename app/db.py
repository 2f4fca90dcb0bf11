"""SQLite persistence: named configurations and runs with their results.

One connection in WAL mode shared under a lock (the server's writes are small
and rare; WAL keeps readers unblocked). The schema is created on open. Every
write commits at once, so a finished run is on disk before it is reported.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

SCHEMA = """
CREATE TABLE IF NOT EXISTS configs (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    name TEXT NOT NULL UNIQUE,
    body TEXT NOT NULL,
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL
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


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


class NotFound(LookupError):
    pass


class Conflict(ValueError):
    pass


class Database:
    def __init__(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._lock = threading.Lock()
        self._conn = sqlite3.connect(path, check_same_thread=False, isolation_level=None)
        self._conn.row_factory = sqlite3.Row
        self._conn.execute("PRAGMA journal_mode=WAL")
        self._conn.execute("PRAGMA synchronous=FULL")
        self._conn.executescript(SCHEMA)

    def close(self) -> None:
        with self._lock:
            self._conn.close()

    def _run(self, sql: str, args: tuple = ()) -> sqlite3.Cursor:
        with self._lock:
            return self._conn.execute(sql, args)

    # -- configurations -------------------------------------------------------

    def create_config(self, name: str, body: dict[str, Any]) -> dict[str, Any]:
        now = _now()
        try:
            cur = self._run(
                "INSERT INTO configs (name, body, created_at, updated_at) VALUES (?, ?, ?, ?)",
                (name, json.dumps(body), now, now),
            )
        except sqlite3.IntegrityError:
            raise Conflict(f"name: a configuration named {name!r} exists already") from None
        return self.get_config(cur.lastrowid)

    def list_configs(self) -> list[dict[str, Any]]:
        rows = self._run("SELECT * FROM configs ORDER BY id").fetchall()
        return [self._config(row) for row in rows]

    def get_config(self, config_id: int) -> dict[str, Any]:
        row = self._run("SELECT * FROM configs WHERE id = ?", (config_id,)).fetchone()
        if row is None:
            raise NotFound(f"configuration {config_id} does not exist")
        return self._config(row)

    def update_config(self, config_id: int, name: str, body: dict[str, Any]) -> dict[str, Any]:
        self.get_config(config_id)
        try:
            self._run(
                "UPDATE configs SET name = ?, body = ?, updated_at = ? WHERE id = ?",
                (name, json.dumps(body), _now(), config_id),
            )
        except sqlite3.IntegrityError:
            raise Conflict(f"name: a configuration named {name!r} exists already") from None
        return self.get_config(config_id)

    def delete_config(self, config_id: int) -> None:
        if self._run("DELETE FROM configs WHERE id = ?", (config_id,)).rowcount == 0:
            raise NotFound(f"configuration {config_id} does not exist")

    @staticmethod
    def _config(row: sqlite3.Row) -> dict[str, Any]:
        return {
            "id": row["id"],
            "name": row["name"],
            **json.loads(row["body"]),
            "created_at": row["created_at"],
            "updated_at": row["updated_at"],
        }

    # -- runs -----------------------------------------------------------------

    def create_run(self, request: dict[str, Any]) -> int:
        cur = self._run(
            "INSERT INTO runs (status, request, created_at) VALUES ('running', ?, ?)",
            (json.dumps(request), _now()),
        )
        return cur.lastrowid

    def finish_run(self, run_id: int, summary: dict[str, Any], series: dict[str, list]) -> None:
        self._run(
            "UPDATE runs SET status = 'finished', summary = ?, series = ?, finished_at = ? "
            "WHERE id = ? AND status = 'running'",
            (json.dumps(summary), json.dumps(series), _now(), run_id),
        )

    def fail_run(self, run_id: int, error: str) -> None:
        self._run(
            "UPDATE runs SET status = 'failed', error = ?, finished_at = ? "
            "WHERE id = ? AND status = 'running'",
            (error, _now(), run_id),
        )

    def abort_interrupted_runs(self) -> int:
        """Runs and studies still 'running' at start-up were cut off by a stop."""
        count = 0
        for table in ("runs", "studies"):
            cur = self._run(
                f"UPDATE {table} SET status = 'aborted', "
                "error = 'the server stopped during the run', finished_at = ? "
                "WHERE status = 'running'",
                (_now(),),
            )
            count += cur.rowcount
        return count

    def list_runs(self) -> list[dict[str, Any]]:
        rows = self._run(
            "SELECT id, status, request, summary, error, created_at, finished_at "
            "FROM runs ORDER BY id DESC"
        ).fetchall()
        return [self._run_row(row, series=False) for row in rows]

    def get_run(self, run_id: int, series: bool = True) -> dict[str, Any]:
        row = self._run("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        if row is None:
            raise NotFound(f"run {run_id} does not exist")
        return self._run_row(row, series=series)

    @staticmethod
    def _run_row(row: sqlite3.Row, series: bool) -> dict[str, Any]:
        out = {
            "id": row["id"],
            "status": row["status"],
            "request": json.loads(row["request"]),
            "summary": json.loads(row["summary"]) if row["summary"] else None,
            "error": row["error"],
            "created_at": row["created_at"],
            "finished_at": row["finished_at"],
        }
        if series:
            out["series"] = json.loads(row["series"]) if row["series"] else None
        return out

    # -- studies (Monte Carlo) ------------------------------------------------

    def create_study(self, kind: str, request: dict[str, Any]) -> int:
        cur = self._run(
            "INSERT INTO studies (kind, status, request, created_at) VALUES (?, 'running', ?, ?)",
            (kind, json.dumps(request), _now()),
        )
        return cur.lastrowid

    def study_progress(self, study_id: int, progress: float) -> None:
        self._run(
            "UPDATE studies SET progress = ? WHERE id = ? AND status = 'running'",
            (progress, study_id),
        )

    def end_study(
        self, study_id: int, status: str, result: dict | None = None, error: str | None = None
    ) -> None:
        self._run(
            "UPDATE studies SET status = ?, result = ?, error = ?, finished_at = ?, "
            "progress = CASE WHEN ? = 'finished' THEN 1 ELSE progress END "
            "WHERE id = ? AND status = 'running'",
            (status, json.dumps(result) if result else None, error, _now(), status, study_id),
        )

    def get_study(self, study_id: int) -> dict[str, Any]:
        row = self._run("SELECT * FROM studies WHERE id = ?", (study_id,)).fetchone()
        if row is None:
            raise NotFound(f"study {study_id} does not exist")
        return self._study(row)

    def list_studies(self) -> list[dict[str, Any]]:
        rows = self._run("SELECT * FROM studies ORDER BY id DESC").fetchall()
        return [self._study(row) for row in rows]

    @staticmethod
    def _study(row: sqlite3.Row) -> dict[str, Any]:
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
