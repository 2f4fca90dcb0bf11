"""The host side of the device protocol: one typed client for every transport.

    with DeviceClient("socket://127.0.0.1:3333") as dev:     # or /dev/ttyACM0, spy://...
        info = dev.hello()
        result = dev.push(parameters_for(config))
        for sample in dev.stream_reference(): ...

Every request is retried on timeout with a fresh request id; replies carrying
another id (late answers to an earlier try) are discarded.
"""

from __future__ import annotations

import struct
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TextIO

from sim import FlightConfig

from . import protocol
from .params import DEFAULT_SAMPLE_PERIOD_S, crc_of, parameters_for
from .spec import (
    PARAM_INDEX,
    PARAMETERS,
    PROTOCOL_VERSION,
    TABLE_CRC32,
    CommitStatus,
    MsgType,
    Nak,
    ParamStatus,
    StartMode,
)
from .trace import Trace
from .transport import Link, LinkError, SerialLike, SerialLink, open_link


class DeviceError(Exception):
    """Base of every device-layer failure; the message says what and where."""


class DeviceTimeout(DeviceError):
    pass


class ProtocolMismatch(DeviceError):
    pass


class RefusedValue(DeviceError):
    def __init__(self, name: str, value: float, status: ParamStatus, staged: float) -> None:
        param = PARAMETERS[PARAM_INDEX[name]] if name in PARAM_INDEX else None
        allowed = f"; allowed {param.allowed()}" if param else ""
        super().__init__(
            f"{name}: device refused {value!r} ({status.name.lower()}{allowed}); "
            f"it keeps {staged!r}"
        )
        self.name, self.value, self.status, self.staged = name, value, status, staged


class CommitRefused(DeviceError):
    def __init__(self, status: CommitStatus, active_crc32: int) -> None:
        super().__init__(
            f"commit refused: {status.name.lower()}; the active set is unchanged "
            f"(CRC32 0x{active_crc32:08X})"
        )
        self.status, self.active_crc32 = status, active_crc32


class CrcMismatch(CommitRefused):
    """The device's CRC32 of its staged block is not the host's: nothing was activated."""


class DeviceRefused(DeviceError):
    """The device answered NAK."""

    def __init__(self, request: MsgType, reason: Nak) -> None:
        super().__init__(f"device refused {request.name}: {reason.name.lower()}")
        self.request, self.reason = request, reason


class SequenceGap(DeviceError):
    pass


class PushFailed(DeviceError):
    """The unit answered, but the block did not become active as sent."""


class DeviceBusy(DeviceError):
    """The link is in use by other work (a HIL run, a verify stream) for longer than
    the caller may wait."""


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


@dataclass(frozen=True)
class Sample:
    seq: int
    t_s: float
    x_m: float
    y_m: float
    f_m: float


@dataclass(frozen=True)
class StreamEnd:
    samples: int
    landing_time_s: float
    landing_range_m: float


class DeviceClient:
    """One link to a unit. `timeout_s` is one try's wait for an answer; a request
    makes `retries` + 1 tries and never takes longer than their sum, whatever
    arrives meanwhile. `port`: an already open pyserial port object to use instead
    of opening `url` (only its public API is used). `trace`: a text file that gets
    one line per frame (see `device.trace`), or a Trace."""

    def __init__(
        self,
        url: str,
        *,
        timeout_s: float = 0.3,
        retries: int = 4,
        port: SerialLike | None = None,
        trace: TextIO | Trace | None = None,
    ) -> None:
        self.url = url
        self.timeout_s = timeout_s
        self.retries = retries
        self._reader = protocol.FrameReader()
        self._frames: list[bytes] = []  # split off the stream, not yet decoded
        self._next_id = 1
        self._trace = Trace(trace) if trace is not None and not isinstance(trace, Trace) else trace
        try:
            self._link: Link = SerialLink(port) if port is not None else open_link(url)
        except LinkError as exc:
            raise DeviceError(f"cannot open {url}: {exc}") from None

    # -- plumbing -------------------------------------------------------------

    def close(self) -> None:
        self._link.close()

    def __enter__(self) -> DeviceClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _send(self, msg_type: MsgType, **fields) -> int:
        request_id = self._next_id
        self._next_id = (self._next_id % 0xFFFF) + 1
        data = protocol.encode(msg_type, request_id, **fields)
        if self._trace:
            self._trace.frame(">", data, protocol.decode(data[:-1]))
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
            raw = self._frames.pop(0)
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

    def _request(self, msg_type: MsgType, reply: MsgType, **fields) -> protocol.Message:
        overall = time.monotonic() + self.timeout_s * (self.retries + 1)
        for _ in range(self.retries + 1):
            request_id = self._send(msg_type, **fields)
            deadline = min(time.monotonic() + self.timeout_s, overall)
            while (msg := self._receive(deadline)) is not None:
                if msg.request_id != request_id:
                    continue  # a late reply to an earlier try, or a stray sample
                if msg.type == MsgType.NAK:
                    raise DeviceRefused(msg_type, Nak(msg.reason))
                if msg.type == reply:
                    return msg
            if time.monotonic() >= overall:
                break
        raise DeviceTimeout(
            f"{self.url}: no answer to {msg_type.name} within "
            f"{self.timeout_s * (self.retries + 1):g} s ({self.retries + 1} tries)"
        )

    # -- the protocol ---------------------------------------------------------

    def hello(self) -> DeviceInfo:
        """Handshake; ProtocolMismatch if the device speaks another version or table."""
        r = self._request(MsgType.HELLO, MsgType.HELLO_REPLY)
        info = DeviceInfo(
            protocol_version=r.protocol_version,
            firmware_version=r.firmware_version,
            board=r.board,
            param_count=r.param_count,
            table_crc32=r.table_crc32,
            max_body=r.max_body,
            configured=bool(r.configured),
            active_crc32=r.active_crc32,
        )
        if info.protocol_version != PROTOCOL_VERSION or info.table_crc32 != TABLE_CRC32:
            raise ProtocolMismatch(
                f"{self.url}: device speaks protocol {info.protocol_version} with table "
                f"0x{info.table_crc32:08X}; this host speaks {PROTOCOL_VERSION} with "
                f"0x{TABLE_CRC32:08X} (rebuild the firmware from this checkout)"
            )
        return info

    def get(self, name: str) -> float:
        r = self._request(MsgType.PARAM_GET, MsgType.PARAM_VALUE, index=PARAM_INDEX[name])
        return r.value

    def set(self, name: str, value: float) -> float:
        """Stage one value; returns the device's read-back. RefusedValue if refused."""
        if name not in PARAM_INDEX:
            raise KeyError(f"unknown parameter {name!r}; known: {', '.join(PARAM_INDEX)}")
        r = self._request(
            MsgType.PARAM_SET, MsgType.PARAM_VALUE, index=PARAM_INDEX[name], value=float(value)
        )
        status = ParamStatus(r.status)
        if status != ParamStatus.OK:
            raise RefusedValue(name, value, status, r.value)
        return r.value

    def commit(self, staged_crc32: int) -> int:
        r = self._request(MsgType.COMMIT, MsgType.COMMIT_REPLY, staged_crc32=staged_crc32)
        status = CommitStatus(r.status)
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
        sample_period_s: float = DEFAULT_SAMPLE_PERIOD_S,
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
        readback = tuple(ReadBack(p.name, values[p.name], self.set(p.name, values[p.name]))
                         for p in PARAMETERS)  # fmt: skip
        inexact = [rb.name for rb in readback if not rb.exact]
        if inexact:
            raise PushFailed(f"read-back differs for {', '.join(inexact)}; nothing committed")
        crc = crc_of(values)
        active = self.commit(crc)
        info = self.hello()
        return PushResult(readback, active, committed=active == crc == info.active_crc32)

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


class ReferenceStream:
    """Samples of one START, in order; `end` is set once the RM has landed."""

    def __init__(self, client: DeviceClient, request_id: int, period: float, timeout: float):
        self._client = client
        self.request_id = request_id
        self.sample_period_s = period
        self.timeout_s = timeout
        self.end: StreamEnd | None = None
        self.active_crc32: int | None = None

    def __iter__(self) -> Iterator[Sample]:
        expected = 0
        # The wait for the next sample of this stream: other frames do not extend it.
        deadline = time.monotonic() + self.timeout_s
        while self.end is None:
            msg = self._client._receive(deadline)
            if msg is None:
                raise DeviceTimeout(
                    f"{self._client.url}: reference stream stalled after {expected} samples"
                )
            if msg.request_id != self.request_id:
                continue
            if msg.type == MsgType.END:
                self.end = StreamEnd(msg.samples, msg.landing_time_s, msg.landing_range_m)
                if msg.samples != expected:
                    raise SequenceGap(f"END reports {msg.samples} samples, {expected} arrived")
                return
            if msg.type != MsgType.SAMPLE:
                continue
            if msg.seq != expected:
                self._client.stop()
                raise SequenceGap(f"sample {msg.seq} arrived where {expected} was due")
            expected += 1
            deadline = time.monotonic() + self.timeout_s
            yield Sample(msg.seq, msg.t_s, msg.x_m, msg.y_m, msg.f_m)

    def poll(self, limit: int = 64) -> list[Sample]:
        """Up to `limit` samples that have arrived, without waiting. Unlike
        iteration, a gap is not an error here: a real-time loop holds the last
        value and counts it. The limit bounds the work of one call when a fast
        stream has filled the link; frames of no interest count too (4 per
        sample), so a peer flooding other frames cannot hold the call."""
        out: list[Sample] = []
        for _ in range(4 * limit):
            if self.end is not None or len(out) >= limit:
                break
            msg = self._client._receive(None)
            if msg is None:
                break
            if msg.request_id != self.request_id:
                continue
            if msg.type == MsgType.END:
                self.end = StreamEnd(msg.samples, msg.landing_time_s, msg.landing_range_m)
            elif msg.type == MsgType.SAMPLE:
                out.append(Sample(msg.seq, msg.t_s, msg.x_m, msg.y_m, msg.f_m))
        return out
