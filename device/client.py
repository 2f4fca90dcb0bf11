"""The host side of the device protocol: one typed client for every transport.

    with DeviceClient("socket://127.0.0.1:3333") as dev:     # or /dev/ttyACM0, COM3
        info = dev.hello()
        result = dev.push(parameters_for(config))
        for sample in dev.stream_reference(): ...

Opening a client starts a session (SESSION): the unit stops any stream or check a
departed host left and starts again from its active set. Every request is retried
on timeout with a fresh request id; replies carrying another id (late answers to
an earlier try) are discarded.
"""

from __future__ import annotations

import hmac
import secrets
import struct
import time
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TextIO

from sim import FlightConfig
from sim.discrete import DEFAULT_PERIOD_S

from . import protocol
from .errors import (
    CommitRefused,
    CrcMismatch,
    DeviceBusy,
    DeviceError,
    DeviceRefused,
    DeviceTimeout,
    FlightFailed,
    PairingRefused,
    ProtocolMismatch,
    PushFailed,
    RefusedValue,
    SequenceGap,
    StagedSetDiffers,
    Unauthentic,
    UnknownCode,
    known,
)
from .params import crc_of, parameters_for, table_readback
from .spec import (
    KEY_BYTES,
    MAC_BYTES,
    NONCE_BYTES,
    PARAM_INDEX,
    PARAMETERS,
    PROTOCOL_VERSION,
    SIGNED_REPLIES,
    TABLE_CRC32,
    TABLES,
    CommitStatus,
    MsgType,
    Nak,
    PairStatus,
    ParamStatus,
    StartMode,
    StorageState,
    UnitState,
    block_bytes,
    reply_mac,
    request_mac,
)
from .stream import ReferenceStream, Sample, StreamEnd
from .trace import Trace
from .transport import Link, LinkError, SerialLike, SerialLink, TcpLink, open_link

__all__ = [
    "CommitRefused",
    "CrcMismatch",
    "DeviceBusy",
    "DeviceClient",
    "DeviceError",
    "DeviceInfo",
    "DeviceRefused",
    "DeviceTimeout",
    "FlightFailed",
    "PairingRefused",
    "ProtocolMismatch",
    "PushFailed",
    "ReferenceStream",
    "RefusedValue",
    "Sample",
    "SequenceGap",
    "SessionStart",
    "StagedSetDiffers",
    "StreamEnd",
    "Unauthentic",
    "UnitStatus",
    "UnknownCode",
]

# The longest a COMMIT may go on checking its flight, however often the unit says
# "checking": the Due needs about 186 s for the worst set (1,000 s at 1 ms steps,
# 15,600 instructions a step at 84 MHz); a peer that says it forever is given up.
COMMIT_CHECK_LIMIT_S = 300.0
BUSY_RETRY_S = 0.1  # between session starts a TCP unit answered busy
# Requests a paired unit takes from a network link only signed (see PROTOCOL.md).
SIGNED = (MsgType.COMMIT, MsgType.START)
_NO_MAC = bytes(MAC_BYTES)


def _bits(value: float) -> bytes:
    return struct.pack("<d", value)


@dataclass(frozen=True)
class DeviceInfo:
    protocol_version: int
    firmware_version: str
    board: str
    param_count: int
    table_crc32: int
    max_body: int
    configured: bool
    active_crc32: int

    def as_dict(self) -> dict:
        return {
            "protocol_version": self.protocol_version,
            "firmware_version": self.firmware_version,
            "board": self.board,
            "param_count": self.param_count,
            "table_crc32": f"0x{self.table_crc32:08X}",
            "max_body": self.max_body,
            "configured": self.configured,
            "active_crc32": f"0x{self.active_crc32:08X}",
        }


@dataclass(frozen=True)
class ReadBack:
    name: str
    sent: float
    read: float

    @property
    def exact(self) -> bool:
        return _bits(self.sent) == _bits(self.read)


@dataclass(frozen=True)
class PushResult:
    readback: tuple[ReadBack, ...]
    active_crc32: int
    committed: bool  # every read-back bit-exact and the device reports our CRC as active
    # The unit's count of sets made active, after this commit (its signed STATUS): the
    # set is this push's as long as the count stays the same, whatever the CRC32 says.
    activations: int

    def scalars(self) -> tuple[ReadBack, ...]:
        """The read-back of the parameters that are not a curve's entries."""
        tabled = {p.name for p in PARAMETERS if p.table}
        return tuple(rb for rb in self.readback if rb.name not in tabled)

    def tables(self) -> dict[str, dict]:
        """Each curve as read back: points, the CRC32 of its parameters, its values,
        and whether every one of its entries (the unused zeros too) read back exact."""
        read = table_readback({rb.name: rb.read for rb in self.readback})
        exact = {rb.name: rb.exact for rb in self.readback}
        for table in TABLES:
            names = [table.count, *(n for c, *_ in table.columns for n in table.names(c))]
            read[table.name]["exact"] = all(exact[n] for n in names)
        return read


@dataclass(frozen=True)
class SessionStart:
    """What opening the session ended: a stream a departed host had left running."""

    was_streaming: bool
    stopped_samples: int
    sessions: int  # session starts since the unit booted, this one included


@dataclass(frozen=True)
class UnitStatus:
    """STATUS: what the unit is doing and what it has counted since boot. Reading it
    changes nothing and stops nothing."""

    configured: bool
    active_crc32: int
    state: UnitState
    sessions: int
    streams_dropped: int  # ended because the peer stopped taking bytes
    frames_lost: int  # frames the link did not take in time
    flights_failed: int  # streams or checks ended by the RM's guard
    busy_refused: int  # requests of a second connection answered busy
    boots: int  # boots the unit's storage has counted (0: no storage)
    storage: StorageState  # whether the active set is kept across power cycles
    paired: bool  # a pairing key is set: a network link needs it for COMMIT and START
    key_id: int  # which key (0: none); see device.pairing.key_label
    wifi_set: bool  # an access point name and password are set
    auth_refused: int  # COMMIT or START refused for a missing or wrong signature
    activations: int  # sets made active since the unit's first boot (kept with the set)


class DeviceClient:
    """One link to a unit. `timeout_s` is one try's wait for an answer; a request
    makes `retries` + 1 tries and never takes longer than their sum, whatever
    arrives meanwhile. `port`: an already open pyserial port object to use instead
    of opening `url` (only its public API is used). `trace`: a text file that gets
    one line per frame (see `device.trace`), or a Trace. `session`: start a session
    (False: a status reader, HELLO and STATUS only, which stops nothing). `key`: the
    pairing key (`device.pairing.read_key_file`): COMMIT and START are signed with it
    and the session's nonce, which a paired unit on a network link requires."""

    def __init__(
        self,
        url: str,
        *,
        timeout_s: float = 0.3,
        retries: int = 4,
        port: SerialLike | None = None,
        trace: TextIO | Trace | None = None,
        session: bool = True,
        commit_limit_s: float = COMMIT_CHECK_LIMIT_S,
        key: bytes | None = None,
    ) -> None:
        self.url = url
        self.timeout_s = timeout_s
        self.retries = retries
        self._reader = protocol.FrameReader()
        self._frames: deque[bytes] = deque()  # split off the stream, not yet decoded
        self._next_id = 1
        self._trace = Trace(trace) if trace is not None and not isinstance(trace, Trace) else trace
        self.commit_limit_s = commit_limit_s
        self._key = key
        self._nonce: bytes | None = None  # this session's, from SESSION_REPLY
        self._host_nonce: bytes | None = None  # ours, sent with SESSION
        self._status_nonce = bytes(NONCE_BYTES)  # the last STATUS's
        self._counter = 0  # of signed requests in this session: each try its own
        self._forged = 0  # replies to the current request that failed their signature
        try:
            self._link: Link = SerialLink(port) if port is not None else open_link(url)
        except LinkError as exc:
            raise DeviceError(f"cannot open {url}: {exc}") from None
        self.session: SessionStart | None = None
        if session:
            try:
                self.session = self._start_session()
            except BaseException:
                self._link.close()
                raise

    # -- plumbing -------------------------------------------------------------

    def close(self) -> None:
        self._link.close()

    def __enter__(self) -> DeviceClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def checking(self) -> bool:
        """Replies must be signed by the paired unit: a key, on a network link (where
        anyone on the WiFi can answer). On a USB link the cable is the unit."""
        return self._key is not None and isinstance(self._link, TcpLink)

    def authentic(self, msg: protocol.Message, extra: bytes = b"") -> bool:
        """A reply the paired unit signs is signed with the key (always True when not
        checking, and for replies that are not signed)."""
        if not self.checking or msg.type not in SIGNED_REPLIES:
            return True
        host: bytes | None
        unit: bytes | None
        if msg.type == MsgType.STATUS_REPLY:
            host, unit = self._status_nonce, bytes(NONCE_BYTES)
        else:
            host = self._host_nonce
            unit = msg.nonce if msg.type == MsgType.SESSION_REPLY else self._nonce
        key = self._key  # (checking: there is one)
        if key is None or host is None or unit is None:
            return False
        body = protocol.body_bytes(msg.type, **msg.fields)[:-MAC_BYTES]
        expected = reply_mac(key, host, unit, msg.type, msg.request_id, body, extra)
        if hmac.compare_digest(expected, msg.mac):
            return True
        self._forged += 1
        return False

    def _signed(self, msg_type: MsgType, fields: dict, block: bytes) -> dict:
        """COMMIT's or START's fields with a fresh counter and the MAC over them and
        `block` (zeros without a key: what a USB link or an unpaired unit takes)."""
        self._counter += 1
        fields = {**fields, "counter": self._counter, "mac": _NO_MAC}
        if self._key is not None and self._nonce is not None:
            body = protocol.body_bytes(msg_type, **fields)[:-MAC_BYTES]
            fields["mac"] = request_mac(self._key, self._nonce, msg_type, body, block)
        return fields

    def _send(self, msg_type: MsgType, *, block: bytes = b"", **fields) -> int:
        if msg_type in SIGNED:
            fields = self._signed(msg_type, fields, block)
        request_id = self._next_id
        self._next_id = (self._next_id % 0xFFFF) + 1
        # A leading delimiter too: whatever partial frame the unit holds (a departed
        # host's, line noise) ends there, and this frame is read whole.
        data = b"\x00" + protocol.encode(msg_type, request_id, **fields)
        if self._trace:
            self._trace.frame(">", data, protocol.decode(data[1:-1]))
        try:
            self._link.write(data)
        except LinkError as exc:
            raise DeviceError(
                f"{self.url}: link lost while sending {msg_type.name}: {exc}"
            ) from None
        return request_id

    def _decoded(self) -> protocol.Message | None:
        """The next valid frame already split off the link; corrupted ones are skipped."""
        while self._frames:
            raw = self._frames.popleft()
            try:
                msg = protocol.decode(raw)
            except protocol.FrameError as exc:
                if self._trace:
                    self._trace.frame("<", raw + b"\x00", None, str(exc))
                continue  # corrupted on the way: the request will be retried
            if self._trace:
                self._trace.frame("<", raw + b"\x00", msg)
            return msg
        return None

    def _read(self, wait: bool) -> None:
        try:
            data = self._link.read(wait)
        except LinkError as exc:
            raise DeviceError(f"{self.url}: link lost: {exc}") from None
        if data:
            self._frames.extend(self._reader.feed(data))

    def _receive(self, deadline: float | None) -> protocol.Message | None:
        """The next valid frame before the deadline, or None once it has passed: the
        clock is read before every frame and every read, so no traffic extends it.
        `deadline` None: a poll, only what the link holds now, without waiting."""
        if deadline is None:
            if (msg := self._decoded()) is not None:
                return msg
            self._read(wait=False)
            return self._decoded()
        while time.monotonic() < deadline:
            if (msg := self._decoded()) is not None:
                return msg
            self._read(wait=True)
        return None

    @property
    def budget_s(self) -> float:
        """The longest one request takes: every try's wait."""
        return self.timeout_s * (self.retries + 1)

    def _await(
        self, request: MsgType, request_ids: set[int], reply: MsgType, deadline: float
    ) -> protocol.Message | None:
        """The reply to any of `request_ids` (the tries of one request: a late answer
        to an earlier try is as good) before the deadline; NAK raises DeviceRefused."""
        while (msg := self._receive(deadline)) is not None:
            if msg.request_id not in request_ids:
                continue  # an answer to another request, or a stray sample
            if msg.type == MsgType.NAK:
                raise DeviceRefused(request, known(Nak, msg.reason, "NAK reason"))
            if msg.type == reply and self.authentic(msg):
                return msg  # (a forged one is dropped: the unit's own may still come)
        return None

    def _request(
        self,
        msg_type: MsgType,
        reply: MsgType,
        tries: set[int] | None = None,
        block: bytes = b"",
        **fields,
    ) -> protocol.Message:
        """Send, and try again on a new id, until a reply; `tries` collects the ids."""
        overall = time.monotonic() + self.budget_s
        tries = set() if tries is None else tries
        self._forged = 0  # (this request's: an earlier one's says nothing of this one)
        for _ in range(self.retries + 1):
            tries.add(self._send(msg_type, block=block, **fields))
            deadline = min(time.monotonic() + self.timeout_s, overall)
            if (msg := self._await(msg_type, tries, reply, deadline)) is not None:
                return msg
            if time.monotonic() >= overall:
                break
        if self._forged:
            raise Unauthentic(
                f"{self.url}: {self._forged} answer(s) to {msg_type.name} were not signed with "
                "the pairing key: the unit is paired with another key, another device answers, "
                "or they were altered on the way"
            )
        raise DeviceTimeout(
            f"{self.url}: no answer to {msg_type.name} within {self.budget_s:g} s "
            f"({self.retries + 1} tries)"
        )

    def _start_session(self) -> SessionStart:
        """SESSION, as the unit's holder. A TCP unit answers a second connection busy:
        a host that has just hung up may not be gone yet, so it is asked again on a
        new connection for one request's budget before DeviceBusy."""
        give_up = time.monotonic() + self.budget_s
        while True:
            self._link.discard_input()  # bytes a departed program left unread on the port
            try:
                self._host_nonce = secrets.token_bytes(NONCE_BYTES)
                r = self._request(
                    MsgType.SESSION, MsgType.SESSION_REPLY, host_nonce=self._host_nonce
                )
                self._nonce, self._counter = r.nonce, 0
                return SessionStart(bool(r.was_streaming), r.stopped_samples, r.sessions)
            except DeviceRefused as exc:
                if exc.reason in (Nak.UNKNOWN_TYPE, Nak.BAD_VERSION):
                    self.hello()  # an older firmware: ProtocolMismatch says which
                if exc.reason != Nak.BUSY:
                    raise
            if time.monotonic() >= give_up or not isinstance(self._link, TcpLink):
                raise DeviceBusy(
                    f"{self.url}: the unit is in use by another connection; try again when "
                    "that host has finished"
                )
            time.sleep(BUSY_RETRY_S)
            self._reconnect()

    def _reconnect(self) -> None:
        """A new TCP connection, with nothing of the old one's bytes."""
        self._link.close()
        self._reader.reset()
        self._frames.clear()
        try:
            self._link = TcpLink(self.url)
        except LinkError as exc:
            raise DeviceError(f"cannot open {self.url}: {exc}") from None

    # -- the protocol ---------------------------------------------------------

    def hello(self) -> DeviceInfo:
        """Handshake; ProtocolMismatch if the device speaks another version or table."""
        r = self._request(MsgType.HELLO, MsgType.HELLO_REPLY)
        info = DeviceInfo(
            protocol_version=r.protocol_version,
            firmware_version=r.firmware_version,
            board=r.board,
            # (the unit's u8 saturates at 255; a unit of this table has its count)
            param_count=len(PARAMETERS) if r.table_crc32 == TABLE_CRC32 else r.param_count,
            table_crc32=r.table_crc32,
            max_body=r.max_body,
            configured=bool(r.configured),
            active_crc32=r.active_crc32,
        )
        if info.protocol_version < PROTOCOL_VERSION:
            raise ProtocolMismatch(
                f"{self.url}: the unit's firmware speaks protocol {info.protocol_version}, "
                f"older than this host's {PROTOCOL_VERSION}: it needs the new firmware "
                "(ocsbench device flash: the manual, 'Flashing and pairing a unit')",
                info,
            )
        if info.protocol_version != PROTOCOL_VERSION or info.table_crc32 != TABLE_CRC32:
            raise ProtocolMismatch(
                f"{self.url}: device speaks protocol {info.protocol_version} with table "
                f"0x{info.table_crc32:08X}; this host speaks {PROTOCOL_VERSION} with "
                f"0x{TABLE_CRC32:08X} (rebuild the firmware from this checkout)",
                info,
            )
        if self.checking:  # HELLO is unsigned (its layout is every version's): STATUS is
            status = self.status()
            if (status.configured, status.active_crc32) != (info.configured, info.active_crc32):
                raise Unauthentic(
                    f"{self.url}: HELLO says active CRC32 0x{info.active_crc32:08X}, the "
                    f"unit's signed STATUS 0x{status.active_crc32:08X}: altered on the way"
                )
        return info

    def status(self) -> UnitStatus:
        self._status_nonce = secrets.token_bytes(NONCE_BYTES)  # what its signature covers
        r = self._request(MsgType.STATUS, MsgType.STATUS_REPLY, nonce=self._status_nonce)
        return UnitStatus(
            configured=bool(r.configured),
            active_crc32=r.active_crc32,
            state=known(UnitState, r.state, "unit state"),
            sessions=r.sessions,
            streams_dropped=r.streams_dropped,
            frames_lost=r.frames_lost,
            flights_failed=r.flights_failed,
            busy_refused=r.busy_refused,
            boots=r.boots,
            storage=known(StorageState, r.storage, "storage state"),
            paired=bool(r.paired),
            key_id=r.key_id,
            wifi_set=bool(r.wifi_set),
            auth_refused=r.auth_refused,
            activations=r.activations,
        )

    def pair(self, key: bytes) -> int:
        """Set the unit's pairing key (over its USB serial port only); returns its id.
        PairingRefused if the unit did not keep it."""
        if len(key) != KEY_BYTES:
            raise ValueError(f"key: {KEY_BYTES} bytes, got {len(key)}")
        r = self._request(MsgType.PAIR, MsgType.PAIR_REPLY, key=key)
        if (status := known(PairStatus, r.status, "PAIR status")) != PairStatus.OK:
            raise PairingRefused("pairing key", status)
        return r.key_id

    def set_wifi(self, ssid: str, password: str) -> None:
        """Set the unit's access point (over its USB serial port only)."""
        r = self._request(MsgType.WIFI, MsgType.WIFI_REPLY, ssid=ssid, password=password)
        if (status := known(PairStatus, r.status, "WIFI status")) != PairStatus.OK:
            raise PairingRefused("WiFi access point", status)

    def get(self, name: str) -> float:
        r = self._request(MsgType.PARAM_GET, MsgType.PARAM_VALUE, index=PARAM_INDEX[name])
        return r.value

    def set(self, name: str, value: float) -> float:
        """Stage one value; returns the device's read-back. RefusedValue if refused."""
        if name not in PARAM_INDEX:
            raise KeyError(f"unknown parameter {name!r} (device.spec.PARAMETERS has the table)")
        r = self._request(
            MsgType.PARAM_SET, MsgType.PARAM_VALUE, index=PARAM_INDEX[name], value=float(value)
        )
        status = known(ParamStatus, r.status, "PARAM_VALUE status")
        if status != ParamStatus.OK:
            raise RefusedValue(name, value, status, r.value)
        return r.value

    def commit(self, staged_crc32: int, values: Mapping[str, float] | None = None) -> int:
        """Activate the staged set if its CRC32 is `staged_crc32`. The unit first flies
        it to check it lands, answering "checking" every COMMIT_PROGRESS_S; each of
        those renews the wait, up to `commit_limit_s` in all. A try whose answers
        stop is sent again (a check already done, landed or refused, answers at once).
        `values`: the staged set by name, which a paired unit's signature covers (with
        a key they are required)."""
        if self._key is not None and values is None:
            raise ValueError("commit: with a pairing key, the staged values are signed: give them")
        block = block_bytes([values[p.name] for p in PARAMETERS]) if values is not None else b""
        limit = time.monotonic() + self.commit_limit_s
        r = None
        while r is None:
            if time.monotonic() >= limit:
                raise DeviceTimeout(
                    f"{self.url}: the unit was still checking the set's flight after "
                    f"{self.commit_limit_s:g} s"
                )
            tries: set[int] = set()  # the unit answers the latest; any is this commit's
            try:
                r = self._request(
                    MsgType.COMMIT, MsgType.COMMIT_REPLY, tries, block, staged_crc32=staged_crc32
                )
            except DeviceRefused as exc:
                # With a key whose signed session holds, the signature is not what failed.
                if exc.reason == Nak.UNAUTHENTICATED and self._key is not None:
                    raise StagedSetDiffers() from None
                raise
            while r is not None and r.status == CommitStatus.CHECKING:
                deadline = min(time.monotonic() + self.budget_s, limit)
                r = self._await(MsgType.COMMIT, tries, MsgType.COMMIT_REPLY, deadline)
        status = known(CommitStatus, r.status, "COMMIT status")
        if status == CommitStatus.CRC_MISMATCH:
            raise CrcMismatch(status, r.active_crc32)
        if status != CommitStatus.OK:
            raise CommitRefused(status, r.active_crc32)
        return r.active_crc32

    def push(
        self,
        config: FlightConfig | Mapping[str, float],
        *,
        target_range_m: float = 0.0,
        sample_period_s: float = DEFAULT_PERIOD_S,
    ) -> PushResult:
        """Set every parameter, compare the read-back bit for bit, commit with the
        block's CRC32 and confirm the device reports it active. Nothing becomes
        active unless the whole block was staged exactly.

        `config` is a flight configuration (its reference flight is what the
        device will fly) or the parameter values by name.
        """
        if isinstance(config, FlightConfig):
            values = parameters_for(
                config, target_range_m=target_range_m, sample_period_s=sample_period_s
            )
        else:
            values = dict(config)
        missing = [p.name for p in PARAMETERS if p.name not in values]
        if missing:
            raise ValueError(f"push needs every parameter; missing: {', '.join(missing)}")
        readback = tuple(
            ReadBack(p.name, values[p.name], self.set(p.name, values[p.name])) for p in PARAMETERS
        )
        inexact = [rb.name for rb in readback if not rb.exact]
        if inexact:
            raise PushFailed(f"read-back differs for {', '.join(inexact)}; nothing committed")
        crc = crc_of(values)
        active = self.commit(crc, values)
        status = self.status()  # (signed where the unit is paired: what HELLO would say)
        committed = active == crc == status.active_crc32 and status.configured
        return PushResult(readback, active, committed=committed, activations=status.activations)

    def stop(self) -> int:
        return self._request(MsgType.STOP, MsgType.STOP_REPLY).samples_sent

    def stream_reference(
        self, mode: StartMode = StartMode.FAST, sample_timeout_s: float = 2.0
    ) -> ReferenceStream:
        """Run the RM from t = 0 with the active set; iterate the samples."""
        try:
            start = self._request(MsgType.START, MsgType.START_REPLY, mode=int(mode))
        except DeviceRefused as exc:
            if exc.reason != Nak.BUSY:
                raise
            self.stop()  # an earlier START went through but its reply was lost
            start = self._request(MsgType.START, MsgType.START_REPLY, mode=int(mode))
        stream = ReferenceStream(self, start.request_id, start.sample_period_s, sample_timeout_s)
        stream.active_crc32 = start.active_crc32  # the set this stream flies
        return stream
