"""What the correction unit holds, kept true.

Every conversation with the unit starts with HELLO, and every HELLO answer is
matched against the set the server believes the unit holds (the last push that
reached COMMIT). Anything that changes the unit behind that belief voids it,
with the reason: another push, a HIL run or self-test (unless the held set is
restored and the unit then reports exactly its CRC32), a unit that reports
another active CRC32, board or firmware than last seen, or another count of
activations than the push left (a set is known by that count, kept with it on the
unit: four chosen bytes forge a CRC32, so an equal CRC32 proves nothing).

"Verified" means: the active set was streamed back after its push and matched
the model of the configuration it was pushed from, and nothing has changed
since. The state lives in SQLite (tables `pushes` and `unit_state`), so it
survives a server restart; the first HELLO after one checks it again.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, TypeVar

from device.client import (
    DeviceBusy,
    DeviceClient,
    DeviceError,
    DeviceInfo,
    DeviceTimeout,
    ProtocolMismatch,
    UnitStatus,
)
from device.verification import compare_active

from .db import ConfigRow, Conflict, Database, PushRow
from .launch import Launch, hex32, stored_launch
from .unit_link import UnitLink

MAX_QUEUED = 8  # device calls waiting for the worker; more: 503 at once

_T = TypeVar("_T")


def unit_of(info: DeviceInfo) -> dict[str, Any]:
    """What HELLO reports, as stored and answered."""
    return {
        "board": info.board,
        "firmware_version": info.firmware_version,
        "protocol_version": info.protocol_version,
        "table_crc32": hex32(info.table_crc32),
        "configured": info.configured,
        "active_crc32": hex32(info.active_crc32) if info.configured else None,
    }


def _identity(unit: dict[str, Any]) -> tuple:
    return unit["board"], unit["firmware_version"], unit["protocol_version"]


def launch_record(launch: Launch) -> dict[str, Any]:
    return {"inputs": launch.inputs.model_dump(), "derived": launch.derived()}


def _what(push: PushRow) -> str:
    """A push in words (not its internal number): the configuration it wrote."""
    if push.get("config_id") is None:
        return "the set pushed without a configuration"
    return f"the set of configuration #{push['config_id']}"


class UnitTracker:
    def __init__(self, db: Database, link: UnitLink) -> None:
        self.db, self.link = db, link
        self._lock = threading.RLock()
        # While a HIL run or the self-test flies its own set: why the held one is not on
        # the unit now (it is pushed back when the work ends).
        self.busy: str | None = None
        # Why the unit did not answer the last time it was asked (None: it answered).
        self.silent: str | None = None
        # The API's device work runs here, one call at a time, off the server's shared
        # worker threads: a silent unit cannot starve /health or anything else.
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="device")
        self._queued = 0

    async def run(self, fn: Callable[..., _T], *args: Any) -> _T:
        """fn(*args) on the device worker; DeviceBusy (a 503) at once when
        MAX_QUEUED calls wait already."""
        if self._queued >= MAX_QUEUED:
            raise DeviceBusy(
                f"{self.link.url}: {self._queued} requests already wait for the "
                "unit; try again when they are answered"
            )
        self._queued += 1
        try:
            return await asyncio.wrap_future(self._worker.submit(fn, *args))
        finally:
            self._queued -= 1

    def shutdown(self) -> None:
        self._worker.shutdown(wait=False, cancel_futures=True)

    def _link_call(
        self,
        work: Callable[[DeviceClient], Any],
        wait_s: float | None = None,
        holder: str | None = None,
        session: bool = True,
    ) -> Any:
        def held(client: DeviceClient) -> Any:
            self.link.holder = holder  # what a caller who cannot wait is told
            try:
                return work(client)
            finally:
                self.link.holder = None

        try:
            return self.link.call(held, wait_s, session)
        except DeviceError as exc:
            if type(exc) in (DeviceError, DeviceTimeout):  # no answer, not a refusal
                self.silent = str(exc)
            raise

    # -- talking to the unit ---------------------------------------------------

    def call(self, work: Callable[[DeviceClient], _T]) -> _T:
        """work(client) after a HELLO that has been observed."""

        def observed(client: DeviceClient) -> _T:
            self._observed_hello(client)
            return work(client)

        return self._link_call(observed)

    def hello(self, wait_s: float | None = None, session: bool = True) -> DeviceInfo:
        """HELLO; `session` False for a status poll (it opens no session, stops nothing)."""
        return self._link_call(self._observed_hello, wait_s, session=session)

    def _observed_hello(self, client: DeviceClient) -> DeviceInfo:
        return self.observed(client)[0]

    def observed(self, client: DeviceClient) -> tuple[DeviceInfo, UnitStatus]:
        """HELLO and STATUS, matched against what is held."""
        try:
            info = client.hello()
        except ProtocolMismatch as exc:  # another firmware or table: nothing held is known
            self.void(f"the unit now speaks another protocol or table ({exc})")
            raise
        # A unit that restarted and loaded its stored set reports the same CRC32: its
        # boot count tells (units with storage), and its session count, which starts
        # again at every boot (also when the storage failed to count the boot).
        status = client.status()
        self.silent = None
        self.observe(info, status)
        return info, status

    # -- matching what the unit reports -----------------------------------------

    def _seen(self, info: DeviceInfo, status: UnitStatus | None = None) -> dict[str, Any]:
        """What the unit reports now; the counts last seen when STATUS was not read."""
        if status is not None:
            counts = {
                "boots": status.boots or None,
                "sessions": status.sessions,
                "activations": status.activations,
            }
        else:
            before = self.db.unit_state()["unit"] or {}
            counts = {k: before.get(k) for k in ("boots", "sessions", "activations")}
        return {**unit_of(info), **counts}

    def observe(self, info: DeviceInfo, status: UnitStatus | None = None) -> None:
        with self._lock:
            seen = self._seen(info, status)
            state = self.db.unit_state()
            before = state["unit"]
            push = self.db.get_push(state["push_id"]) if state["push_id"] else None
            push_id, reason = state["push_id"], state["reason"]
            if push is not None:
                held = hex32(push["crc32"])
                # (in the past tense: a reason is kept with the push it voided, and read
                # later, when the unit may hold something else again)
                what = _what(push)
                if not info.configured:
                    reason = (
                        f"the unit reported no active set (it had held CRC32 {held}, {what}): "
                        "it was reset or power-cycled"
                    )
                elif info.active_crc32 != push["crc32"]:
                    reason = (
                        f"the unit reported active CRC32 {seen['active_crc32']} (it had held "
                        f"{held}, {what}): something else changed it"
                    )
                elif (
                    None not in (seen["activations"], pushed := push["unit"].get("activations"))
                    and seen["activations"] != pushed
                ):  # (None: a push before the count)
                    reason = (
                        f"the unit activated another set since {what} was pushed (its count "
                        f"of activations was {seen['activations']}, {pushed} after the push): "
                        f"whatever its CRC32 ({held}) says, it may fly other values; push and "
                        "verify it again"
                    )
                elif before is not None and before.get("boots") not in (None, seen["boots"]):
                    reason = (
                        f"the unit restarted (boot {seen['boots']}; it was at boot "
                        f"{before['boots']}) and loaded its stored set {held}: push and "
                        "verify it again"
                    )
                elif before is not None and (before.get("sessions") or 0) > (seen["sessions"] or 0):
                    reason = (
                        f"the unit restarted (its session count went from {before['sessions']} "
                        f"to {seen['sessions']}) and reported its set {held} again: push and "
                        "verify it again"
                    )
                elif before is not None and _identity(before) != _identity(seen):
                    why = (
                        f"the unit reported board {seen['board']} firmware "
                        f"{seen['firmware_version']} (it was {before['board']} firmware "
                        f"{before['firmware_version']})"
                    )
                    self.db.void_pushes(why, push_id=push["id"])
                    reason = None
                else:
                    reason = None
                if reason is not None:  # the unit no longer holds the push
                    self.db.void_pushes(reason, push_id=push["id"])
                    push_id = None
            elif info.configured:
                unchanged = before is not None and before["active_crc32"] == seen["active_crc32"]
                if not (unchanged and reason):
                    reason = (
                        f"the unit holds a set this server did not push "
                        f"(CRC32 {seen['active_crc32']})"
                    )
            elif before is not None and before["configured"]:
                reason = "the unit reported no active set: it was reset or power-cycled"
            self.db.set_unit_state(push_id, seen, reason)

    def pushed(
        self,
        launch: Launch,
        info: DeviceInfo,
        *,
        source: str,
        activations: int,
        config: ConfigRow | None = None,
        verification: dict[str, Any] | None = None,
        pushed_revision: int | None = None,
    ) -> int:
        """Record a push the unit confirmed (its active CRC32 is the block's) and the
        unit's count of activations after it: the set is the push's while it stays.
        `pushed_revision`: the revision the block was written from, when an earlier one
        than the configuration's (a set restored as it was first pushed)."""
        with self._lock:
            old = self.db.unit_state()["push_id"]
            push_id = self.db.add_push(
                {
                    "config_id": config["id"] if config else None,
                    "config_revision": config["revision"] if config else None,
                    "pushed_revision": pushed_revision if config else None,
                    "source": source,
                    "crc32": launch.crc32,
                    "launch": launch_record(launch),
                    "unit": {**unit_of(info), "activations": activations},
                    "verified_at": verification["verified_at"] if verification else None,
                    "verification": verification,
                }
            )
            if old is not None and old != push_id:
                what = f"configuration {config['id']}" if config else source
                self.db.void_pushes(f"replaced on the unit by push {push_id} ({what})", push_id=old)
            self.db.set_unit_state(push_id, {**self._seen(info), "activations": activations}, None)
            changed = self._config_changed(self.db.known_push(push_id))
            if changed:  # edited (or deleted) while it was being pushed
                self.db.void_pushes(f"{changed} (during the push)", push_id=push_id)
            return push_id

    def void(self, reason: str, info: DeviceInfo | None = None) -> None:
        with self._lock:
            state = self.db.unit_state()
            if state["push_id"] is not None:
                self.db.void_pushes(reason, push_id=state["push_id"])
            unit = self._seen(info) if info is not None else state["unit"]
            self.db.set_unit_state(None, unit, reason)

    def switch(self, url: str | None) -> None:
        """Use another unit: what the server knew of the old one says nothing of it, so
        the held push is void and nothing is known of the new unit until it answers.
        Conflict (409) when the unit is busy or the new one does not answer: the
        server then keeps the unit it had."""
        old = self.link.url
        was = f"the embedded emulator ({old})" if self.link.emulated else old

        def forget() -> None:  # under the link's lock: no device work sees a mix
            now = f"the embedded emulator ({self.link.url})" if url is None else url
            self.void(f"the server switched to unit {now} (was {was}): push and verify on it")
            with self._lock:
                state = self.db.unit_state()
                self.db.set_unit_state(None, None, state["reason"])  # nothing known of it
            self.silent = None

        if self.busy is not None:
            raise Conflict(f"the unit is busy ({self.busy}): switch when it ends")
        try:
            self.link.switch(url, wait_s=1.0, then=forget)
        except DeviceBusy as exc:
            raise Conflict(f"the unit is busy ({exc}): switch when it ends") from None
        except DeviceError as exc:
            raise Conflict(f"{exc}; the server still uses {was}") from None

    def config_edited(self, before: ConfigRow, after: ConfigRow) -> None:
        """A configuration's inputs were edited (`before` -> `after`, a new revision).
        An edit outside the unit's block (the same CRC32: the measured wind, say) leaves
        what the unit holds of it, pushed or verified, as it was: its pushes describe the
        new revision. Any other edit voids them. (A verify or push meanwhile sees the same
        block: `_config_changed` voids none.)"""
        derived = after["derived"]
        assert derived is not None  # (an edit is derived whole when saved)
        crc32 = int(derived["crc32"], 16)
        with self._lock:
            if _derives(before, crc32):
                self.db.carry_pushes(after["id"], before["revision"], after["revision"], crc32)
            else:
                self.db.void_pushes(
                    f"configuration {after['id']} ({after['name']}) was edited after its push",
                    config_id=after["id"],
                )

    def void_config(self, config_id: int, reason: str) -> None:
        """A configuration was edited or deleted: its pushes no longer describe it."""
        with self._lock:
            self.db.void_pushes(reason, config_id=config_id)

    # -- what is held ------------------------------------------------------------

    def held_push(self) -> PushRow | None:
        """The push the unit holds (void or not), or None when it holds no known set."""
        state = self.db.unit_state()
        return self.db.get_push(state["push_id"]) if state["push_id"] else None

    def config_state(self, config: ConfigRow) -> tuple[str, str | None, PushRow | None]:
        """(state, void reason, push) of a stored configuration."""
        push = self.db.latest_push(config["id"], config["revision"])
        if push is None:
            return "draft", None, None
        if push["void_reason"] is not None:
            return "void", push["void_reason"], push
        held = self.db.unit_state()["push_id"] == push["id"]
        busy, silent = self.busy, self.silent
        if busy is not None and held:
            return "void", f"{busy}; this set is pushed back when it ends", push
        if silent is not None and held:  # not voided: it is itself again if the unit is
            return "void", f"the unit does not answer ({silent}): unknown until it does", push
        return ("verified" if push["verified_at"] else "pushed"), None, push

    # -- the work that changes or checks the unit ---------------------------------

    def changing(self, work: Callable[[DeviceClient], Any], what: str) -> Any:
        """Work that writes its own set (a HIL run, the self-test). Afterwards the set
        held before is restored; it stays verified only if the unit then reports
        exactly its CRC32. Otherwise it is void, with `what` as the reason."""

        url = self.link.url  # the unit this work was asked of

        def run(client: DeviceClient) -> Any:
            if self.link.url != url:
                raise DeviceBusy(
                    f"the server switched to unit {self.link.url} before {what} "
                    f"could start on {url}: nothing was written"
                )
            before = self._observed_hello(client)
            held = self.held_push()
            if held is not None and held["void_reason"] is not None:
                held = None  # nothing valid to keep
            self.busy = f"{what} (in progress)"
            try:
                return work(client)
            finally:
                try:
                    self._settle(client, held, what, before)
                finally:
                    self.busy = None

        return self._link_call(run, holder=what)

    def _settle(
        self, client: DeviceClient, held: PushRow | None, what: str, before: DeviceInfo
    ) -> None:
        try:
            info, status = client.hello(), client.status()
        except DeviceError as exc:
            self.void(f"{what}; the unit did not answer afterwards ({exc})")
            return
        if held is not None and status.activations == held["unit"].get("activations"):
            self.observe(info, status)  # the held set is untouched: nothing was activated
            return
        if held is None:  # nothing valid was held: nothing to push back
            if (info.configured, info.active_crc32) == (before.configured, before.active_crc32):
                self.observe(info, status)
            else:
                self.void(
                    f"{what} (CRC32 {hex32(info.active_crc32)}); no valid set was held "
                    "before, so none was pushed back",
                    info,
                )
            return
        reason = f"{what} (CRC32 {hex32(info.active_crc32)})"
        held = self.db.known_push(held["id"])  # as it is now: edited or deleted meanwhile?
        if held["void_reason"] is not None:
            self.void(
                f"{reason}; the set held before was voided meanwhile ({held['void_reason']})", info
            )
            return
        launch = stored_launch(**held["launch"])
        try:
            result = client.push(launch.values)
            info = client.hello()
        except DeviceError as exc:
            self.void(f"{reason}; restoring push {held['id']} failed: {exc}", info)
            return
        if not (info.configured and info.active_crc32 == held["crc32"]):
            self.void(f"{reason}; restoring push {held['id']} did not take", info)
            return
        config = self.db.get_config_or_none(held["config_id"]) if held["config_id"] else None
        if config is not None and config["revision"] != held["config_revision"]:
            config = None
        verification = None
        if held["verified_at"]:
            verified = held["verification"]
            assert verified is not None  # (recorded with verified_at)
            verification = {
                **verified,
                "verified_at": held["verified_at"],
                "restored": f"restored after {what}; the unit reports CRC32 "
                f"{hex32(info.active_crc32)}, the verified set's",
            }
        self.pushed(
            launch,
            info,
            source=f"restored after {what}",
            activations=result.activations,
            config=config,
            verification=verification,
            pushed_revision=held["pushed_revision"],
        )

    def _config_changed(self, push: PushRow) -> str | None:
        """Why the push no longer describes its configuration, or None."""
        if push["config_id"] is None:
            return None
        config = self.db.get_config_or_none(push["config_id"])
        if config is None:
            return f"configuration {push['config_id']} was deleted"
        if config["revision"] != push["config_revision"] and not _derives(config, push["crc32"]):
            return f"configuration {push['config_id']} was edited after its push"
        return None

    def verify(self) -> dict[str, Any]:
        """Stream the unit's active set and compare it with the model of the
        configuration it was pushed from. Writes nothing to the unit."""

        def work(client: DeviceClient) -> dict[str, Any]:
            info = self._observed_hello(client)
            if not info.configured:
                raise Conflict("the unit holds no active set: push a configuration, then verify")
            push = self.held_push()
            if push is None:
                reason = self.db.unit_state()["reason"] or "unknown origin"
                raise Conflict(
                    f"the unit holds CRC32 {hex32(info.active_crc32)}, a set this server "
                    f"cannot account for ({reason}); nothing was written: push a "
                    "configuration, then verify"
                )
            changed = self._config_changed(push)
            if changed:
                raise Conflict(
                    f"{push['void_reason'] or changed}: the unit holds an earlier version of "
                    "it; push it again, then verify"
                )
            launch = stored_launch(**push["launch"])
            result = compare_active(client, launch.flight(), push["crc32"])
            after, status = self.observed(client)
            if after.active_crc32 != push["crc32"]:
                result["ok"] = False
            result["active_crc32"] = hex32(after.active_crc32)
            with self._lock:
                # An edit or a deletion of its configuration may have landed meanwhile.
                now = self.db.known_push(push["id"])
                changed = self._config_changed(now)
                if now["void_reason"] != push["void_reason"] or changed:
                    result["ok"] = False
                    result["void_reason"] = now["void_reason"] or changed
                if result["ok"]:
                    unit = {**unit_of(after), "activations": status.activations}
                    self.db.verify_push(push["id"], result, unit)
                else:
                    self.db.record_failed_verification(push["id"], result)
            result["push_id"] = push["id"]
            result["config_id"] = push["config_id"]
            result["verified_at"] = self.db.known_push(push["id"])["verified_at"]
            return result

        return self._link_call(work, holder="a verification (streaming the held set)")


def _derives(config: ConfigRow, crc32: int) -> bool:
    """The configuration (a stored row) derives the unit's block of CRC32 `crc32`: an
    edit between the two was outside the block (the measured wind, say)."""
    derived = config["derived"]
    return derived is not None and derived["crc32"] == hex32(crc32)
