"""Every failure of the device layer, each saying in words what the unit answered."""

from __future__ import annotations

from enum import IntEnum
from typing import TypeVar

from sim.bounds import MAX_IDEAL_DELTA_V_MPS, MAX_PROPELLANT_FRACTION

from .spec import (
    MAX_FLIGHT_TIME_S,
    PARAM_INDEX,
    PARAMETERS,
    CommitStatus,
    EndStatus,
    MsgType,
    Nak,
    PairStatus,
    ParamStatus,
)


class DeviceError(Exception):
    """Base of every device-layer failure; the message says what and where."""


class DeviceTimeout(DeviceError):
    pass


class ProtocolMismatch(DeviceError):
    """The unit speaks another protocol or table; `info`: what its HELLO said (a
    DeviceInfo: HELLO's layout is every version's)."""

    def __init__(self, message: str, info: object) -> None:
        super().__init__(message)
        self.info = info


class UnknownCode(DeviceError):
    """A code this host does not know: another firmware, or a peer that is no unit."""


Code = TypeVar("Code", bound=IntEnum)


def known(kind: type[Code], value: int, what: str) -> Code:
    """`value` as a member of `kind`; UnknownCode (a DeviceError, one line) if it is none."""
    try:
        return kind(value)
    except ValueError:
        raise UnknownCode(
            f"the unit answered an unknown {what} code {value} (another firmware, or a "
            "peer that is no OCS unit)"
        ) from None


PARAM_REFUSALS = {
    ParamStatus.OUT_OF_RANGE: "out of range",
    ParamStatus.UNKNOWN_INDEX: "unknown to the unit (another parameter table?)",
    ParamStatus.BUSY: "the unit is busy (streaming its reference flight or checking a commit)",
    ParamStatus.NOT_FINITE: "not a finite, normal number (NaN, infinite or subnormal)",
}


class RefusedValue(DeviceError):
    def __init__(self, name: str, value: float, status: ParamStatus, staged: float) -> None:
        param = PARAMETERS[PARAM_INDEX[name]] if name in PARAM_INDEX else None
        why = PARAM_REFUSALS.get(status, status.name.lower())
        if status == ParamStatus.OUT_OF_RANGE and param:
            why += f"; allowed {param.allowed()}"
        super().__init__(f"{name}: the unit refused {value!r}: {why}; it keeps {staged!r}")
        self.name, self.value, self.status, self.staged = name, value, status, staged


COMMIT_REFUSALS = {
    CommitStatus.CRC_MISMATCH: "the unit's CRC32 of its staged set is not the host's",
    CommitStatus.INVALID_SET: (
        "the vehicle breaks a rule (propellant lighter than the rocket and at most "
        f"{MAX_PROPELLANT_FRACTION:.0%} of it, ideal Δv at most {MAX_IDEAL_DELTA_V_MPS:g} m/s)"
    ),
    CommitStatus.BUSY: "the unit is busy (streaming its reference flight or checking a commit)",
    CommitStatus.NOT_FINITE: "a staged value is NaN, infinite or subnormal",
    CommitStatus.FLIGHT_NOT_FINITE: (
        "the unit flew the set to check it: its reference flight stops being finite"
    ),
    CommitStatus.FLIGHT_TOO_LONG: (
        f"the unit flew the set to check it: its reference flight does not land within "
        f"{MAX_FLIGHT_TIME_S:g} s"
    ),
}


class CommitRefused(DeviceError):
    def __init__(self, status: CommitStatus, active_crc32: int) -> None:
        why = COMMIT_REFUSALS.get(status, status.name.lower())
        super().__init__(
            f"commit refused: {why}; the active set is unchanged (CRC32 0x{active_crc32:08X})"
        )
        self.status, self.active_crc32 = status, active_crc32


class CrcMismatch(CommitRefused):
    """The device's CRC32 of its staged block is not the host's: nothing was activated."""


NAK_WORDS = {
    Nak.UNAUTHENTICATED: (
        "the unit is paired and this request was not signed with its key (give the "
        "unit's key file: --key-file, or OCS_DEVICE_KEY_FILE for the server)"
    ),
    Nak.USB_ONLY: "pairing and WiFi settings are taken over the unit's USB serial port only",
}


class DeviceRefused(DeviceError):
    """The device answered NAK."""

    def __init__(self, request: MsgType, reason: Nak) -> None:
        why = NAK_WORDS.get(reason, reason.name.lower())
        super().__init__(f"device refused {request.name}: {why}")
        self.request, self.reason = request, reason


class StagedSetDiffers(DeviceRefused):
    """A signed COMMIT refused by a unit whose signed session this host holds: the key
    is the unit's (the session's answers were signed with it), so the set it staged
    is not the one this host signed and read back."""

    def __init__(self) -> None:
        DeviceError.__init__(
            self,
            "commit refused: the set the unit staged is not the one this host signed and "
            "read back (its values were changed on the way); nothing was activated",
        )
        self.request, self.reason = MsgType.COMMIT, Nak.UNAUTHENTICATED


PAIR_WORDS = {
    PairStatus.NO_STORAGE: "this unit has nowhere to keep it (no NVS or pairing file)",
    PairStatus.WRITE_FAILED: "the unit could not write it to its storage",
    PairStatus.BAD_VALUE: (
        "refused: an all-zero key, an SSID not 1-32 bytes, or a password not 8-63 "
        "printable ASCII characters"
    ),
    PairStatus.BUSY: "the unit is busy (streaming its reference flight or checking a commit)",
}


class PairingRefused(DeviceError):
    """PAIR or WIFI not taken: the unit keeps what it had."""

    def __init__(self, what: str, status: PairStatus) -> None:
        why = PAIR_WORDS.get(status, status.name.lower())
        super().__init__(f"{what} not set: {why}; the unit keeps what it had")
        self.status = status


class SequenceGap(DeviceError):
    pass


class Unauthentic(DeviceError):
    """With a pairing key on a network link: a reply the paired unit would have signed
    was not signed with the key — another device answers, or the bytes were altered."""


class PushFailed(DeviceError):
    """The unit answered, but the block did not become active as sent."""


class DeviceBusy(DeviceError):
    """The link is in use by other work (a HIL run, a verify stream, another
    connection) for longer than the caller may wait."""


FLIGHT_FAILURES = {
    EndStatus.NOT_FINITE: "its state stopped being finite",
    EndStatus.TOO_LONG: f"it had not landed after {MAX_FLIGHT_TIME_S:g} s",
}


class FlightFailed(DeviceError):
    """The unit's RM ended a stream by its own guard: the flight did not land."""

    def __init__(self, url: str, status: EndStatus, samples: int) -> None:
        why = FLIGHT_FAILURES.get(status, status.name.lower())
        super().__init__(
            f"{url}: the unit's reference flight ended without landing after {samples} "
            f"samples: {why}"
        )
        self.status, self.samples = status, samples
