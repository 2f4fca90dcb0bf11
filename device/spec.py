"""The device protocol and parameter table: the one definition.

Everything the firmware and the host must agree on lives here: message types
and their bodies, status and NAK codes, the parameter table, and the physical
constants the reference model needs. `device.codegen` turns it into the C++
header `firmware/OcsCore/src/ocs/protocol_generated.h`; a test fails when that
file is stale. The parameter defaults and bounds are read from `sim` (the vehicle and
flight-config models), so the firmware never carries a hand-copied constant.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import struct
import sys
import zlib
from dataclasses import dataclass, replace
from enum import IntEnum

from sim import WIND_MODELS, FlightConfig, Site, Vehicle, bounds
from sim import atmosphere as isa

# The density fit's, re-exported: the generated header takes them from here.
from sim.density_fit import DENSITY_FIT_HIGH as DENSITY_FIT_HIGH
from sim.density_fit import DENSITY_FIT_LOW as DENSITY_FIT_LOW
from sim.density_fit import DENSITY_FIT_OFFSET as DENSITY_FIT_OFFSET
from sim.density_fit import DENSITY_FIT_SCALE as DENSITY_FIT_SCALE
from sim.density_fit import DENSITY_POLYNOMIAL
from sim.discrete import DEFAULT_PERIOD_S
from sim.flight import MAX_FLIGHT_TIME_S

PROTOCOL_VERSION = 5
# The table of protocol 4: the same parameters, so a unit flashed with this firmware
# reads the set its earlier firmware stored (tests/device/test_spec.py re-derives it).
EARLIER_TABLE_CRC32 = 0x2FB85369
DAC_TOP = 4095  # the highest code of the unit's 12-bit DAC (the analog output of f_m)
MAX_BODY = 96  # bytes of message body, the largest body below (WIFI)
FRAME_OVERHEAD = 6  # version, type, request id (2), CRC-16 (2)

# Sessions and the unit's bounds (see PROTOCOL.md, "Sessions").
# The longest the unit waits for room to write one frame: a host that pauses less
# (a busy laptop, a lockstep HIL run) keeps its stream.
WRITE_TIMEOUT_S = 2.0
# The longest one holder keeps the unit from answering another host: a frame it does
# not take costs one write bound, later ones none (it loses its session at the next),
# plus the unit's own work meanwhile. (ocs/link.h; tests/device/test_holder_bounds.py)
HOLDER_BOUND_S = WRITE_TIMEOUT_S + 1.0
# A TCP holder silent this long with nothing running is closed. Long enough for a
# host still reading a stream's buffered tail after END (the unit cannot see that).
IDLE_TIMEOUT_S = 60.0
GUEST_TIMEOUT_S = 1.0  # a second TCP connection waits this long for its first request
COMMIT_PROGRESS_S = 0.1  # while a COMMIT checks the flight: a "checking" reply this often

# Pairing (see PROTOCOL.md, "Pairing"): on a network link a paired unit takes COMMIT
# and START only with MAC = HMAC-SHA256(key, MAC_DOMAIN | nonce | type | body before
# the mac)[:MAC_BYTES], the nonce from this session's SESSION_REPLY.
KEY_BYTES = 32
MAC_BYTES = 16
NONCE_BYTES = 16
MAC_DOMAIN = b"ocs-bench mac 1\x00"
REPLY_DOMAIN = b"ocs-bench reply 1\x00"  # the unit's signed replies (see PROTOCOL.md)
KEY_ID_DOMAIN = b"ocs-bench key id 1\x00"
SSID_MAX = 32  # bytes, as 802.11 allows
PASSWORD_MIN, PASSWORD_MAX = 8, 63  # WPA2 passphrase: printable ASCII


class MsgType(IntEnum):
    HELLO = 0x01
    PARAM_GET = 0x02
    PARAM_SET = 0x03
    COMMIT = 0x04
    START = 0x05
    STOP = 0x06
    SESSION = 0x07
    STATUS = 0x08
    PAIR = 0x09
    WIFI = 0x0A
    HELLO_REPLY = 0x81
    PARAM_VALUE = 0x83
    COMMIT_REPLY = 0x84
    START_REPLY = 0x85
    STOP_REPLY = 0x86
    SESSION_REPLY = 0x87
    STATUS_REPLY = 0x88
    PAIR_REPLY = 0x89
    WIFI_REPLY = 0x8A
    SAMPLE = 0x90
    END = 0x91
    NAK = 0xFF


class Nak(IntEnum):
    """Why a request was refused as a whole (a NAK frame)."""

    BAD_LENGTH = 1  # body size wrong for its type
    UNKNOWN_TYPE = 2
    BAD_VERSION = 3  # protocol version byte differs
    NOT_CONFIGURED = 4  # START before any COMMIT
    BUSY = 5  # not allowed while streaming or checking, or another connection holds the unit
    BAD_ARGUMENT = 6  # e.g. an unknown START mode
    UNAUTHENTICATED = 7  # a paired unit on a network link: no valid MAC, or a replay
    USB_ONLY = 8  # PAIR and WIFI are taken over the USB serial link only


class ParamStatus(IntEnum):
    OK = 0
    OUT_OF_RANGE = 1  # refused, the staged value is unchanged
    UNKNOWN_INDEX = 2
    BUSY = 3  # refused while streaming or checking a COMMIT
    NOT_FINITE = 4  # NaN, infinite or subnormal: refused, the staged value is unchanged


class CommitStatus(IntEnum):
    OK = 0
    CRC_MISMATCH = 1  # the host's CRC32 is not the staged block's: nothing changes
    INVALID_SET = 2  # fails a cross-parameter rule (fuel heavier than the rocket)
    BUSY = 3
    NOT_FINITE = 4  # a staged value is NaN, infinite or subnormal
    FLIGHT_NOT_FINITE = 5  # the reference flight's state stops being finite
    FLIGHT_TOO_LONG = 6  # the reference flight does not land within MAX_FLIGHT_TIME_S
    CHECKING = 7  # not an answer yet: the unit is flying the set to check it lands


class PairStatus(IntEnum):
    """PAIR_REPLY and WIFI_REPLY: whether the unit now keeps it."""

    OK = 0  # stored; a network link now needs the key (PAIR), the AP uses it (WIFI)
    NO_STORAGE = 1  # this build has nowhere to keep it: nothing changed
    WRITE_FAILED = 2  # the write failed: nothing changed
    BAD_VALUE = 3  # an all-zero key, an empty SSID, a password not 8-63 printable ASCII
    BUSY = 4  # not while streaming or checking


class EndStatus(IntEnum):
    """How a reference stream ended (END); anything but LANDED is the RM's own guard."""

    LANDED = 0
    NOT_FINITE = 1  # the state stopped being finite: the stream ends there
    TOO_LONG = 2  # no impact within MAX_FLIGHT_TIME_S


class StorageState(IntEnum):
    """What the unit's storage holds (STATUS): the committed set across power cycles."""

    NONE = 0  # this build has no storage
    EMPTY = 1  # nothing stored, nothing committed since boot
    LOADED = 2  # the active set was loaded from storage at boot; no COMMIT since
    STORED = 3  # the active set was committed since boot and stored
    DISCARDED = 4  # at boot, a stored record did not check (corrupt, another table)
    WRITE_FAILED = 5  # the last write failed: the active set is not stored


class UnitState(IntEnum):
    IDLE = 0
    STREAMING = 1
    CHECKING = 2  # flying a committed set before it becomes active


class StartMode(IntEnum):
    PACED = 0  # one sample per sample period of the device's own clock
    FAST = 1  # as fast as the link takes them


# Field types: struct code and C++ type.
FIELD_TYPES = {
    "u8": ("B", "uint8_t"),
    "u16": ("H", "uint16_t"),
    "u32": ("I", "uint32_t"),
    "f64": ("d", "double"),
    "str16": ("16s", "char"),  # NUL-padded text, 16 bytes
    "str32": ("32s", "char"),
    "str64": ("64s", "char"),
    "b16": ("16s", "uint8_t"),  # raw bytes
    "b32": ("32s", "uint8_t"),
}
TEXT_KINDS = ("str16", "str32", "str64")

# The body of every message, field by field, little-endian and packed.
MESSAGES: dict[MsgType, tuple[tuple[str, str], ...]] = {
    MsgType.HELLO: (),
    MsgType.HELLO_REPLY: (
        ("protocol_version", "u8"),
        # The parameters, saturated at 255: this layout is every version's (a u8 here),
        # the table has more since version 4; table_crc32 says which table it is.
        ("param_count", "u8"),
        ("max_body", "u16"),
        ("table_crc32", "u32"),
        ("active_crc32", "u32"),  # 0 while nothing is active
        ("configured", "u8"),
        ("firmware_version", "str16"),
        ("board", "str16"),
    ),
    MsgType.PARAM_GET: (("index", "u16"),),
    MsgType.PARAM_SET: (("index", "u16"), ("value", "f64")),
    MsgType.PARAM_VALUE: (("index", "u16"), ("status", "u8"), ("value", "f64")),
    # counter and mac: the pairing's (see PROTOCOL.md); zeros where no key is needed.
    MsgType.COMMIT: (("staged_crc32", "u32"), ("counter", "u32"), ("mac", "b16")),
    # mac on a reply: the paired unit's signature (zeros when unpaired), see PROTOCOL.md.
    MsgType.COMMIT_REPLY: (
        ("status", "u8"),
        ("active_crc32", "u32"),
        # Sets made active since the unit's first boot (kept with the set): a set is
        # known by this count, not by its CRC32, which four chosen bytes can forge.
        ("activations", "u32"),
        ("mac", "b16"),
    ),
    MsgType.START: (("mode", "u8"), ("counter", "u32"), ("mac", "b16")),
    MsgType.START_REPLY: (("active_crc32", "u32"), ("sample_period_s", "f64"), ("mac", "b16")),
    MsgType.STOP: (),
    MsgType.STOP_REPLY: (("samples_sent", "u32"),),
    MsgType.SESSION: (("host_nonce", "b16"),),  # the host's: what the unit's replies cover
    MsgType.SESSION_REPLY: (
        ("stopped_samples", "u32"),  # samples of a stream this session start ended
        ("was_streaming", "u8"),
        ("sessions", "u32"),  # session starts since boot, this one included
        ("nonce", "b16"),  # this session's: what COMMIT's and START's MAC covers
        ("mac", "b16"),
    ),
    MsgType.STATUS: (("nonce", "b16"),),  # the host's: what the reply's mac covers
    MsgType.STATUS_REPLY: (
        ("configured", "u8"),
        ("active_crc32", "u32"),
        ("state", "u8"),  # UnitState
        ("sessions", "u32"),
        ("streams_dropped", "u32"),  # ended because the peer stopped taking bytes
        ("frames_lost", "u32"),  # frames the link did not take within WRITE_TIMEOUT_S
        ("flights_failed", "u32"),  # streams or checks the RM's guard ended
        ("busy_refused", "u32"),  # requests of a second connection answered busy
        ("boots", "u32"),  # boots the storage has counted (0: no storage)
        ("storage", "u8"),  # StorageState
        ("paired", "u8"),  # a pairing key is set: a network link needs it
        ("key_id", "u32"),  # of the key (0: none), to tell which key without showing it
        ("wifi_set", "u8"),  # an access point name and password are set
        ("auth_refused", "u32"),  # COMMIT or START refused for a missing or wrong MAC
        ("activations", "u32"),  # as COMMIT_REPLY's
        ("mac", "b16"),
    ),
    MsgType.PAIR: (("key", "b32"),),
    MsgType.PAIR_REPLY: (("status", "u8"), ("key_id", "u32")),
    MsgType.WIFI: (("ssid", "str32"), ("password", "str64")),
    MsgType.WIFI_REPLY: (("status", "u8"),),
    MsgType.SAMPLE: (
        ("seq", "u32"),
        ("t_s", "f64"),
        ("x_m", "f64"),
        ("y_m", "f64"),
        ("f_m", "f64"),
        ("dac_code", "u16"),  # what the analog output shows: f_m on the 12-bit DAC
    ),
    MsgType.END: (
        ("samples", "u32"),
        ("landing_time_s", "f64"),
        ("landing_range_m", "f64"),
        ("status", "u8"),  # EndStatus
        ("mac", "b16"),  # covers the stream's samples too (their SHA-256)
    ),
    MsgType.NAK: (("reason", "u8"), ("rejected_type", "u8")),
}


def is_normal(value: float) -> bool:
    """Finite and not subnormal (0 is normal here): what the unit takes as a value."""
    return math.isfinite(value) and (value == 0.0 or abs(value) >= sys.float_info.min)


def body_format(msg: MsgType) -> str:
    return "<" + "".join(FIELD_TYPES[kind][0] for _, kind in MESSAGES[msg])


def body_size(msg: MsgType) -> int:
    return struct.calcsize(body_format(msg))


@dataclass(frozen=True)
class CurveTable:
    """A curve the unit holds (thrust against time, Cd against Mach, the RM's wind
    against height): a count
    parameter, then each column's MAX_CURVE_POINTS values as parameters of their own
    (`thrust_time_s[0]` ...), so PARAM_SET/GET, the read-back, the block CRC32 and
    the stored record carry tables as they carry every value. Rows past the count
    are 0 (checked at COMMIT): one block for one curve."""

    name: str  # the model's field: thrust_curve, drag_curve (Vehicle), reference_wind_profile
    count: str  # the parameter holding the number of points
    columns: tuple[tuple[str, str, bounds.Bound, str], ...]  # (name, unit, bound, meaning)
    minimum_points: int
    description: str

    def names(self, column: str) -> list[str]:
        return [f"{column}[{i}]" for i in range(CURVE_POINTS)]


CURVE_POINTS = bounds.MAX_CURVE_POINTS
THRUST_TIME = bounds.Bound(0.0, bounds.BURN_TIME_S.high, "s", "a thrust curve's time")
TABLES = (
    CurveTable(
        "thrust_curve",
        "thrust_points",
        (
            ("thrust_time_s", "s", THRUST_TIME, "time of point i, from the launcher's exit"),
            ("thrust_n", "N", bounds.CURVE_THRUST, "thrust at point i, linear between points"),
        ),
        2,
        "the motor (a constant one is 2 points); times from 0, strictly increasing, the last "
        "the burnout; at the flight's charge temperature",
    ),
    CurveTable(
        "drag_curve",
        "drag_points",
        (
            ("drag_mach", "", bounds.CURVE_MACH, "Mach number of row i"),
            ("drag_cd", "", bounds.CURVE_CD, "Cd of row i on the caliber area, x drag_form_factor"),
        ),
        1,
        "Cd against Mach (a constant Cx is 1 row); Mach strictly increasing, held beyond the ends",
    ),
    CurveTable(
        "reference_wind_profile",
        "wind_points",
        (
            (
                "wind_altitude_m",
                "m",
                bounds.PROFILE_ALTITUDE_M,
                "height of row i above the launcher",
            ),
            ("wind_mps", "m/s", bounds.WIND_MPS, "the RM's wind at row i, > 0 headwind"),
        ),
        1,
        "the RM's wind against height, the forecast (a constant wind is 1 row); heights "
        "strictly increasing, linear between rows, held beyond the ends",
    ),
)


@dataclass(frozen=True)
class Param:
    index: int
    name: str
    bound: bounds.Bound  # its unit, its interval, whole numbers only (a code, a count)
    default: float
    description: str
    table: str | None = None  # the curve a table entry belongs to (see CurveTable)

    # (the generated table's columns, as the firmware names them)
    @property
    def unit(self) -> str:
        return self.bound.unit

    @property
    def minimum(self) -> float:
        return self.bound.low

    @property
    def maximum(self) -> float:
        return self.bound.high

    @property
    def min_inclusive(self) -> bool:
        return not self.bound.low_open

    @property
    def max_inclusive(self) -> bool:
        return not self.bound.high_open

    @property
    def integer(self) -> bool:
        return self.bound.integer

    def accepts(self, value: float) -> bool:
        return is_normal(value) and self.bound.accepts(value)

    def allowed(self) -> str:
        if self.integer:
            return f"a whole number {self.minimum:g}-{self.maximum:g}"
        return self.bound.allowed()


def _with_unit(bound: bounds.Bound, unit: str) -> bounds.Bound:
    return replace(bound, unit=unit, why="")


def _parameters() -> tuple[Param, ...]:
    vehicle, config = Vehicle(), FlightConfig()
    of = bounds.Bound.of_field
    rows: list[tuple[str, bounds.Bound, float, str]] = [
        ("pitch_rad", of(FlightConfig, "pitch_rad", "rad"), config.pitch_rad, "launch angle γ0"),
        (
            "target_range_m",
            bounds.Bound(0.0, bounds.RANGE_M.high, "m"),
            0.0,
            f"target range as planned; 0: not set (the host sends 0 or {bounds.RANGE_M.allowed()})",
        ),
        (
            "sample_period_s",
            _with_unit(bounds.SAMPLE_PERIOD_S, "s"),
            DEFAULT_PERIOD_S,
            "the RM's step and the sample period",
        ),
        (
            "analog_offset_m",
            _with_unit(bounds.ANALOG_OFFSET_M, "m"),
            0.0,
            "f_m at the DAC's lowest code (the analog output)",
        ),
        (
            "analog_span_m",
            _with_unit(bounds.ANALOG_SPAN_M, "m"),
            20000.0,
            "f_m across the DAC's codes; the host sends 1.1 × the flight's largest slant range",
        ),
    ]
    for name, unit, doc in (
        ("mass_kg", "kg", "mass at launch"),
        ("fuel_mass_kg", "kg", "propellant, < mass_kg (checked at COMMIT)"),
        ("caliber_m", "m", "reference diameter"),
        ("launch_speed_mps", "m/s", "speed leaving the launcher"),
        ("drag_form_factor", "", "scales the drag table's Cd"),
    ):
        rows.append((name, of(Vehicle, name, unit), getattr(vehicle, name), doc))
    codes = ", ".join(f"{i} {model}" for i, model in enumerate(WIND_MODELS))
    rows.append(
        (
            "reference_wind_model",
            bounds.Bound(0.0, len(WIND_MODELS) - 1.0, integer=True),
            0.0,
            f"the RM's wind model: {codes} (see the manual, 'Wind models')",
        )
    )
    # The site's air (the standard atmosphere's values by default: the unit is always
    # sent all three, the host filling in the standard's where the operator gave none).
    for name, unit, default, doc in (
        ("site_altitude_m", "m", 0.0, "the launcher above sea level (geopotential)"),
        ("ground_temperature_c", "°C", isa.STANDARD_TEMPERATURE_C, "the air at the launcher"),
        (
            "ground_pressure_hpa",
            "hPa",
            isa.STANDARD_PRESSURE_HPA,
            "the station pressure at the launcher (checked against the site's altitude at COMMIT)",
        ),
    ):
        rows.append((name, of(Site, name, unit), default, doc))
    params = [
        Param(i, name, bound, float(default), doc)
        for i, (name, bound, default, doc) in enumerate(rows)
    ]
    # The curves. Defaults: the study's motor (T0 over the burn time), its Cx, the
    # study's reference wind.
    burn, thrust, cx = vehicle.burn_time_s, vehicle.thrust_n, vehicle.drag_coefficient
    assert burn is not None and thrust is not None and cx is not None  # (the study's motor)
    defaults: dict[str, list[float]] = {
        "thrust_time_s": [0.0, burn],
        "thrust_n": [thrust, thrust],
        "drag_mach": [0.0],
        "drag_cd": [cx],
        "wind_altitude_m": [0.0],
        "wind_mps": [config.wind_mps],
    }
    for table in TABLES:
        count = bounds.Bound(float(table.minimum_points), float(CURVE_POINTS), integer=True)
        points = float(len(defaults[table.columns[0][0]]))
        doc = f"points of the {table.name}: {table.description}"
        params.append(Param(len(params), table.count, count, points, doc))
        for column, unit, bound, doc in table.columns:
            values = defaults[column] + [0.0] * (CURVE_POINTS - len(defaults[column]))
            for i, name in enumerate(table.names(column)):
                params.append(
                    Param(
                        len(params),
                        name,
                        _with_unit(bound, unit),
                        float(values[i]),
                        doc,
                        table=table.name,
                    )
                )
    return tuple(params)


PARAMETERS = _parameters()
PARAM_INDEX = {p.name: p.index for p in PARAMETERS}
# The curve each parameter belongs to (its count and its entries), None for the others.
TABLE_OF = {p.name: p.table for p in PARAMETERS} | {t.count: t.name for t in TABLES}
# Every index is a u16 of PARAM_GET/SET/VALUE (since version 4; HELLO_REPLY's u8
# param_count saturates).
assert len(PARAMETERS) <= 0xFFFF, "the parameter table outgrew the protocol's u16 index"

# Model constants the firmware's RM uses: sim.atmosphere's, so both sides fly the
# same atmosphere (its three layers, 0-32 km).
CONSTANTS = {
    "PI": math.pi,
    "G0": isa.G0,
    "R_AIR": isa.R_AIR,
    "GAMMA_AIR": isa.GAMMA_AIR,
    "ISA_T0": isa.T0,
    "ISA_P0": isa.P0,
    "ISA_RHO0": isa.RHO0,
    "ISA_LAPSE_TROPOSPHERE": isa.LAPSE_TROPOSPHERE,
    "ISA_H_TROPOPAUSE": isa.H_TROPOPAUSE,
    "ISA_T_TROPOPAUSE": isa.T_TROPOPAUSE,
    "ISA_P_TROPOPAUSE": isa.P_TROPOPAUSE,
    "ISA_EXP_TROPOSPHERE": isa.EXP_TROPOSPHERE,
    "ISA_SCALE_ISOTHERMAL": isa.SCALE_ISOTHERMAL,
    "ISA_H_STRATOSPHERE": isa.H_STRATOSPHERE,
    "ISA_LAPSE_STRATOSPHERE": isa.LAPSE_STRATOSPHERE,
    "ISA_P_STRATOSPHERE": isa.P_STRATOSPHERE,
    "ISA_EXP_STRATOSPHERE": isa.EXP_STRATOSPHERE,
    "KELVIN": isa.KELVIN,
    # The site's rule (the ground pressure against the standard's at its altitude).
    "GROUND_PRESSURE_RATIO_LOW": bounds.GROUND_PRESSURE_RATIO.low,
    "GROUND_PRESSURE_RATIO_HIGH": bounds.GROUND_PRESSURE_RATIO.high,
    # The vehicle's cross-field rules, checked at COMMIT as sim.bounds does.
    "MAX_PROPELLANT_FRACTION": bounds.MAX_PROPELLANT_FRACTION,
    "MAX_IDEAL_DELTA_V_MPS": bounds.MAX_IDEAL_DELTA_V_MPS,
    # The RM's own guard: a flight not down by then ends (END too_long).
    "MAX_FLIGHT_TIME_S": MAX_FLIGHT_TIME_S,
    "WRITE_TIMEOUT_S": WRITE_TIMEOUT_S,
    "HOLDER_BOUND_S": HOLDER_BOUND_S,
    "IDLE_TIMEOUT_S": IDLE_TIMEOUT_S,
    "GUEST_TIMEOUT_S": GUEST_TIMEOUT_S,
    "COMMIT_PROGRESS_S": COMMIT_PROGRESS_S,
    "KEY_BYTES": KEY_BYTES,
    "MAC_BYTES": MAC_BYTES,
    "NONCE_BYTES": NONCE_BYTES,
    "DAC_TOP": DAC_TOP,
    "SSID_MAX": SSID_MAX,
    "PASSWORD_MIN": PASSWORD_MIN,
    "PASSWORD_MAX": PASSWORD_MAX,
}
# The constants PROTOCOL.md names (its "Limits" table).
LIMITS = (
    "WRITE_TIMEOUT_S",
    "HOLDER_BOUND_S",
    "IDLE_TIMEOUT_S",
    "GUEST_TIMEOUT_S",
    "COMMIT_PROGRESS_S",
    "MAX_FLIGHT_TIME_S",
    "MAX_PROPELLANT_FRACTION",
    "MAX_IDEAL_DELTA_V_MPS",
)


def canonical_definition() -> bytes:
    """The bytes the table CRC32 covers: protocol version, messages, parameters."""
    lines = [f"ocs-bench protocol {PROTOCOL_VERSION}"]
    for msg, fields in MESSAGES.items():
        lines.append(f"msg {msg.name} {msg.value} " + ",".join(f"{n}:{k}" for n, k in fields))
    for p in PARAMETERS:
        lines.append(
            f"param {p.index} {p.name} {p.unit} {p.minimum!r} {p.maximum!r} "
            f"{int(p.min_inclusive)}{int(p.max_inclusive)} {p.default!r}"
            + (" integer" if p.integer else "")
        )
    for name, value in CONSTANTS.items():
        lines.append(f"const {name} {value!r}")
    lines.append("density_fit " + " ".join(repr(c) for c in DENSITY_POLYNOMIAL))
    lines.append(f"mac {MAC_DOMAIN.hex()} {KEY_ID_DOMAIN.hex()} {REPLY_DOMAIN.hex()}")
    return "\n".join(lines).encode()


TABLE_CRC32 = zlib.crc32(canonical_definition())


def block_crc32(values: list[float]) -> int:
    """CRC32 of a parameter block (block_bytes)."""
    return zlib.crc32(block_bytes(values))


def key_id(key: bytes) -> int:
    """What identifies a pairing key without showing it (STATUS, PAIR_REPLY): never 0."""
    digest = hashlib.sha256(KEY_ID_DOMAIN + key).digest()
    return int.from_bytes(digest[:4], "little") or 1


def block_bytes(values: list[float]) -> bytes:
    """A parameter block: the values in index order, little-endian doubles."""
    return struct.pack(f"<{len(values)}d", *values)


def request_mac(
    key: bytes, nonce: bytes, msg_type: int, body_before_mac: bytes, block: bytes = b""
) -> bytes:
    """The MAC a paired unit checks on a COMMIT (`block`: the staged block's bytes, which
    a CRC32 alone does not pin) or a START from a network link."""
    message = MAC_DOMAIN + nonce + bytes([msg_type]) + body_before_mac + block
    return hmac.new(key, message, hashlib.sha256).digest()[:MAC_BYTES]


def dac_code(f_m: float, offset_m: float, span_m: float) -> int:
    """The unit's analog output code for f_m, computed as the firmware does: the
    fraction of the span, scaled, rounded half up, clipped to the DAC's codes."""
    x = (f_m - offset_m) / span_m * float(DAC_TOP)
    if not x > 0.0:  # (NaN too)
        return 0
    if x >= DAC_TOP:
        return DAC_TOP
    return math.floor(x + 0.5)


# The replies a paired unit signs, and what they are signed over (see reply_mac).
SIGNED_REPLIES = (
    MsgType.SESSION_REPLY,
    MsgType.COMMIT_REPLY,
    MsgType.START_REPLY,
    MsgType.END,
    MsgType.STATUS_REPLY,
)


def reply_mac(
    key: bytes,
    host_nonce: bytes,
    unit_nonce: bytes,
    msg_type: int,
    request_id: int,
    body_before_mac: bytes,
    extra: bytes = b"",
) -> bytes:
    """A paired unit's signature of a reply: the host's nonce (SESSION's, or STATUS's
    own), the session's nonce (zeros for STATUS), the type, the request id, the body,
    and for END the SHA-256 of the stream's SAMPLE bodies."""
    message = (
        REPLY_DOMAIN
        + host_nonce
        + unit_nonce
        + bytes([msg_type])
        + struct.pack("<H", request_id)
        + body_before_mac
        + extra
    )
    return hmac.new(key, message, hashlib.sha256).digest()[:MAC_BYTES]
