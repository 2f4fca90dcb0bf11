"""A reference stream: the samples of one START, read through the client that
started it, with the waits and length bounds a stream has."""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import protocol
from .errors import DeviceTimeout, FlightFailed, SequenceGap, Unauthentic
from .spec import MAX_FLIGHT_TIME_S, EndStatus, MsgType

if TYPE_CHECKING:
    from .client import DeviceClient


@dataclass(frozen=True)
class Sample:
    seq: int
    t_s: float
    x_m: float
    y_m: float
    f_m: float
    dac_code: int  # the unit's analog output for f_m (spec.dac_code)


@dataclass(frozen=True)
class StreamEnd:
    samples: int
    landing_time_s: float
    landing_range_m: float


class ReferenceStream:
    """Samples of one START, in order; `end` is set once the RM has landed. An END
    from the RM's own guard (no landing) raises FlightFailed; a stream longer than
    any flight the unit may fly is stopped and refused."""

    def __init__(self, client: DeviceClient, request_id: int, period: float, timeout: float):
        self._client = client
        self.request_id = request_id
        self.sample_period_s = period
        self.timeout_s = timeout
        self.end: StreamEnd | None = None
        self.active_crc32: int | None = None
        # t = 0, one per period up to MAX_FLIGHT_TIME_S, and the one that passes it.
        self.max_samples = math.ceil(MAX_FLIGHT_TIME_S / period) + 2 if period > 0 else 0
        self._samples = hashlib.sha256()  # every SAMPLE's body: END's signature covers it

    def _sampled(self, msg: protocol.Message) -> None:
        if self._client.checking:  # (only a signed END is checked against them)
            self._samples.update(protocol.body_bytes(MsgType.SAMPLE, **msg.fields))

    def _ended(self, msg: protocol.Message) -> None:
        if not self._client.authentic(msg, self._samples.digest()):
            raise Unauthentic(
                f"{self._client.url}: the stream's END is not signed with the pairing key over "
                "the samples that arrived: another device streamed, or samples were altered"
            )
        status = EndStatus(msg.status) if msg.status in EndStatus._value2member_map_ else None
        if status != EndStatus.LANDED:
            self.end = StreamEnd(msg.samples, math.nan, math.nan)
            raise FlightFailed(self._client.url, status or EndStatus.NOT_FINITE, msg.samples)
        self.end = StreamEnd(msg.samples, msg.landing_time_s, msg.landing_range_m)

    def _check_length(self, samples: int) -> None:
        if samples > self.max_samples:
            self._client.stop()
            raise SequenceGap(
                f"{self._client.url}: the stream passed {self.max_samples} samples, more than "
                f"a {MAX_FLIGHT_TIME_S:g} s flight has at {self.sample_period_s:g} s: stopped"
            )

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
                self._ended(msg)
                if msg.samples != expected:
                    raise SequenceGap(f"END reports {msg.samples} samples, {expected} arrived")
                return
            if msg.type != MsgType.SAMPLE:
                continue
            if msg.seq != expected:
                self._client.stop()
                raise SequenceGap(f"sample {msg.seq} arrived where {expected} was due")
            expected += 1
            self._sampled(msg)
            self._check_length(expected)
            deadline = time.monotonic() + self.timeout_s
            yield Sample(msg.seq, msg.t_s, msg.x_m, msg.y_m, msg.f_m, msg.dac_code)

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
                self._ended(msg)
            elif msg.type == MsgType.SAMPLE:
                self._sampled(msg)
                self._check_length(msg.seq + 1)
                out.append(Sample(msg.seq, msg.t_s, msg.x_m, msg.y_m, msg.f_m, msg.dac_code))
        return out
