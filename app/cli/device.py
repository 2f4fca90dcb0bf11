"""`ocsbench device …`: run the firmware here, and talk to a device on any link."""

from __future__ import annotations

import argparse
import getpass
import ipaddress
import os
import signal
import sys
from pathlib import Path

from device.client import DeviceClient, DeviceError
from device.discovery import MDNS_LISTEN_S, find_units, probe
from device.emulator import TARGETS, TRANSPORTS, EmulatorError, start_emulator
from device.pairing import (
    KeyFileError,
    key_label,
    new_key_file,
    password_problem,
    read_key_file,
    read_secret_line,
    ssid_problem,
)
from device.params import crc_of, parameters_for
from device.spec import PARAMETERS, PASSWORD_MAX, PASSWORD_MIN, SSID_MAX, StorageState
from device.verification import TOLERANCE_M, compare_active, self_test
from sim import FlightConfig, solve_pitch
from sim.config import DEFAULT_WIND_MPS

from ..errors import InputError
from . import flash
from .options import (
    PITCH,
    RANGE,
    WIND,
    add_json_option,
    add_key_option,
    add_vehicle_option,
    add_wind_model_options,
    config_from,
    key_from,
    one_of,
    wind_models_from,
    within,
)
from .output import print_json

VERIFY_TOLERANCE_M = TOLERANCE_M


def register(commands: argparse._SubParsersAction) -> None:
    group = commands.add_parser("device", help="the correction unit: emulate, inspect, push")
    sub = group.add_subparsers(dest="device_command", required=True, parser_class=type(group))

    p = sub.add_parser("emulate", help="run the firmware on this machine; print its URL")
    p.add_argument("--target", choices=TARGETS, default="host")
    p.add_argument("--transport", choices=TRANSPORTS, default="pty")
    p.add_argument(
        "--port", type=within(0, 65535, integer=True), default=0, help="TCP port (0: any free one)"
    )
    p.add_argument(
        "--storage",
        type=Path,
        metavar="FILE",
        help="a file standing in for the board's flash: the unit keeps its committed set "
        "across restarts (default: it keeps nothing)",
    )
    p.add_argument(
        "--pairing",
        type=Path,
        metavar="FILE",
        help="a file standing in for the board's NVS: its pairing key and access point. "
        "pty: `device pair` writes it; tcp: a paired file makes the unit take COMMIT and "
        "START only signed with the key (default: unpaired)",
    )
    p.set_defaults(run=run_emulate)

    p = sub.add_parser(
        "pair",
        help="over the unit's USB serial port: set its pairing key (and its WiFi access point)",
    )
    _add_port(p)
    p.add_argument(
        "--new-key",
        action="store_true",
        help="write a fresh random key to --key-file first (a new file, mode 600)",
    )
    p.add_argument("--ssid", metavar="NAME", help=f"the access point's name (1-{SSID_MAX} bytes)")
    p.add_argument(
        "--password-file",
        metavar="FILE",
        help=f"the access point's WPA2 password ({PASSWORD_MIN}-{PASSWORD_MAX} printable ASCII) "
        "from this file's first "
        "line; default with --ssid: asked for at the terminal",
    )
    add_json_option(p)
    p.set_defaults(run=run_pair)

    p = sub.add_parser(
        "list", help="units on this machine's serial ports (by USB IDs), and URLs probed"
    )
    p.add_argument(
        "--probe",
        action="append",
        default=[],
        metavar="URL",
        help="also ask this URL (a tty, COM3, socket://HOST:PORT) with HELLO; repeatable",
    )
    p.add_argument(
        "--mdns-s",
        type=within(0, 30, unit="s"),
        default=MDNS_LISTEN_S,
        metavar="S",
        help=f"listen this long for ESP32 units advertised by mDNS (0: not at all; "
        f"default {MDNS_LISTEN_S:g})",
    )
    p.add_argument(
        "--mdns-interface",
        action="append",
        metavar="ADDR",
        help="listen for mDNS on this address only (repeatable; default: every interface)",
    )
    add_json_option(p)
    p.set_defaults(run=run_list)

    p = sub.add_parser(
        "info", help="versions, board, parameter table, state and counters (stops nothing)"
    )
    _add_port(p)
    add_json_option(p)
    p.set_defaults(run=run_info)

    p = sub.add_parser("push", help="set the pre-launch parameters, read back, commit")
    _add_port(p)
    _add_launch(p, required=True)
    add_vehicle_option(p)
    p.add_argument(
        "--tables",
        action="store_true",
        help="print the thrust and drag tables' points as read back",
    )
    add_json_option(p)
    p.set_defaults(run=run_push)

    p = sub.add_parser(
        "verify",
        help="without --range/--wind: the self-test (pushes the calibration point, streams, "
        "compares); with push's options: checks, without writing, that the unit holds "
        "that configuration and streams it within 0.1 m of the model",
    )
    _add_port(p)
    _add_launch(p, required=False)
    add_vehicle_option(p)
    add_json_option(p)
    p.set_defaults(run=run_verify)

    flash.register(sub)


def _add_launch(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument("--range", type=RANGE, required=required, metavar="M", dest="range_m")
    p.add_argument(
        "--wind",
        type=WIND,
        metavar="MPS",
        help="reference wind (required, or a wind profile: not both)",
    )
    p.add_argument("--pitch", type=PITCH, metavar="RAD", help="default: solved from range")
    # The unit's RM flies --reference-wind-model (or --wind-model), the site's air and
    # --reference-wind-profile (or --wind-profile) when given, else --wind.
    add_wind_model_options(p)


def _add_port(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--port", required=True, metavar="URL", help="tty path, COM3, socket://HOST:PORT"
    )
    p.add_argument(
        "--trace",
        metavar="FILE",
        help="write every frame to FILE: time, direction, decoded message, hex",
    )
    add_key_option(p)


def _client(
    args: argparse.Namespace, session: bool = True, timeout_s: float = 0.3, signed: bool = True
) -> DeviceClient:
    """`signed` False: the key file is not the unit's key to sign with (`pair` sets it)."""
    trace = None
    if args.trace is not None:
        try:  # (closed when the command exits); only its owner reads it, as a key file
            fd = os.open(args.trace, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            trace = os.fdopen(fd, "w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"--trace: cannot write {args.trace}: {exc.strerror}") from None
    try:
        return DeviceClient(
            args.port,
            trace=trace,
            session=session,
            key=key_from(args) if signed else None,
            timeout_s=timeout_s,
        )
    except DeviceError as exc:
        raise InputError(f"--port: {exc}") from None


def run_emulate(args: argparse.Namespace) -> None:
    if args.pairing is not None and args.transport == "pty" and not Path(args.pairing).exists():
        # (Over TCP the firmware refuses a missing record: it would take unsigned commits.)
        print(
            f"ocsbench device emulate: --pairing {args.pairing}: no pairing record yet: an "
            "empty NVS (`ocsbench device pair` writes it)",
            file=sys.stderr,
        )
    try:
        emulator = start_emulator(
            args.target, args.transport, args.port, storage=args.storage, pairing=args.pairing
        )
    except EmulatorError as exc:
        raise InputError(str(exc)) from None
    print(emulator.url, flush=True)

    def on_term(signum, frame):
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, on_term)
    try:
        emulator.process.wait()
    except KeyboardInterrupt:
        pass
    finally:
        emulator.stop()
    if emulator.process.returncode not in (0, -signal.SIGTERM):
        code = emulator.process.returncode
        raise SystemExit(f"ocsbench device emulate: the firmware exited with status {code}")


def run_list(args: argparse.Namespace) -> None:
    """Listed serial ports are not opened (the Due's programming port resets the board
    when opened); --probe asks a URL with HELLO, which changes nothing on a unit."""
    for address in args.mdns_interface or []:
        try:
            ipaddress.IPv4Address(address)
        except ValueError:
            raise InputError(f"--mdns-interface: an IPv4 address, got {address!r}") from None
    found, why_not_mdns = find_units(args.mdns_s, args.mdns_interface)
    if why_not_mdns:
        print(f"ocsbench device list: {why_not_mdns}", file=sys.stderr)
    found += [probe(url) for url in args.probe]
    if args.json:
        print_json([c.as_dict() for c in found])
        return
    if not found:
        print(
            "no unit found: no known USB board or bridge, none advertised by mDNS (try --probe URL)"
        )
        return
    for c in found:
        state = "answered" if c.answered and not c.error else c.error or "not opened"
        ids = f" {c.vid:04x}:{c.pid:04x}" if c.vid is not None else ""
        print(f"{c.kind:<7} {c.url:<32}{ids} {c.description} — {state}")


def run_info(args: argparse.Namespace) -> None:
    """HELLO and STATUS: a read, so it opens no session and stops nothing (a TCP
    unit held by another host answers these too)."""
    with _client(args, session=False) as dev:
        out = dev.hello().as_dict()
        status = dev.status()
    out.update(
        state=status.state.name.lower(),
        sessions=status.sessions,
        streams_dropped=status.streams_dropped,
        frames_lost=status.frames_lost,
        flights_failed=status.flights_failed,
        busy_refused=status.busy_refused,
        boots=status.boots,
        storage=status.storage.name.lower(),
        paired=status.paired,
        key_id=key_label(status.key_id),
        wifi_set=status.wifi_set,
        auth_refused=status.auth_refused,
        activations=status.activations,
    )
    if args.json:
        print_json(out)
        return
    for key, value in out.items():
        print(f"{key:<18} {value}")


def _wifi_password(args: argparse.Namespace) -> str:
    if args.password_file is not None:
        try:
            return read_secret_line(args.password_file)
        except KeyFileError as exc:
            raise InputError(f"--password-file: {exc}") from None
    if not sys.stdin.isatty():
        raise InputError("--password-file: needed with --ssid when no terminal can ask for it")
    return getpass.getpass(f"WiFi password for {args.ssid!r}: ")


def run_pair(args: argparse.Namespace) -> None:
    """PAIR (and WIFI) over USB serial: the unit keeps them in its NVS. Read-only
    session: nothing the unit runs is stopped, and the active set is untouched."""
    if args.key_file is None:
        raise InputError("--key-file: required (the file the key is read from, or written to)")
    if args.password_file is not None and args.ssid is None:
        raise InputError("--password-file: only with --ssid")
    password = None
    if args.ssid is not None:
        if problem := ssid_problem(args.ssid):
            raise InputError(f"--ssid: {problem}")
        password = _wifi_password(args)
        if problem := password_problem(password):
            raise InputError(f"WiFi password: {problem}")
    try:
        key = new_key_file(args.key_file) if args.new_key else read_key_file(args.key_file)
    except KeyFileError as exc:
        raise InputError(f"--key-file: {exc}") from None
    # Opening an ESP32 board's serial port resets it on most boards (DTR/RTS), and it
    # boots for about a second, printing its ROM's text: a longer wait for HELLO.
    # (Not signed with the key being set: over TCP that read a unit paired with another
    # key as "unsigned answers"; the unit's real answer is that PAIR is USB only.)
    with _client(args, session=False, timeout_s=1.0, signed=False) as dev:
        dev.hello()
        key_id = dev.pair(key)
        if password is not None:
            dev.set_wifi(args.ssid, password)
        status = dev.status()
    out = {"paired": status.paired, "key_id": key_label(key_id), "wifi_set": status.wifi_set}
    if args.json:
        print_json(out)
        return
    print(f"paired: key {key_label(key_id)} (from {args.key_file})")
    if password is not None:
        print(f"access point {args.ssid!r} set: the unit serves it now (on an ESP32)")


def _block(args: argparse.Namespace) -> tuple[FlightConfig, dict[str, float]]:
    """The configuration push's options describe, and the unit's block for it."""
    models = wind_models_from(args)
    profile = models["reference_wind_profile"] or models["wind_profile"]
    if args.wind is None and profile is None:
        raise InputError("--wind: required (the reference wind, m/s), or a wind profile")
    option = "--reference-wind-profile" if models["reference_wind_profile"] else "--wind-profile"
    one_of(args.wind, "--wind", profile, option)
    wind = DEFAULT_WIND_MPS if args.wind is None else args.wind  # (not flown with a profile)
    reference_model = models["reference_wind_model"] or models["wind_model"]
    if args.pitch is None:
        config = config_from(args, models, wind_mps=wind)
        pitch = solve_pitch(
            args.range_m,
            args.wind,
            config.vehicle,
            wind_model=reference_model,
            charge_temperature_c=models["charge_temperature_c"],
            site=models["site"],
            wind_profile=config.effective_reference_wind_profile,
        ).pitch_rad
    else:  # (its type checked the bounds)
        pitch = args.pitch
    config = config_from(args, models, pitch_rad=pitch, wind_mps=wind)
    try:
        return config, parameters_for(config, target_range_m=args.range_m)
    except ValueError as exc:
        raise InputError(str(exc)) from None


def run_push(args: argparse.Namespace) -> None:
    config, values = _block(args)
    with _client(args) as dev:
        dev.hello()
        result = dev.push(values)
        storage = dev.status().storage
    if storage == StorageState.WRITE_FAILED:
        print(
            "ocsbench device push: warning: the unit could not store the set: it is active "
            "now but a reset loses it",
            file=sys.stderr,
        )
    if args.json:
        print_json(
            {
                "committed": result.committed,
                "active_crc32": f"0x{result.active_crc32:08X}",
                **config.wind_models(),
                "readback": [
                    {"name": rb.name, "sent": rb.sent, "read": rb.read, "exact": rb.exact}
                    for rb in result.readback
                ],
                "tables": result.tables(),
            }
        )
        return
    units = {p.name: p.unit for p in PARAMETERS}
    for rb in result.scalars():
        mark = "ok" if rb.exact else "DIFFERS"
        print(f"{rb.name:<20} {rb.read!r:>22} {units[rb.name]:<4} {mark}")
    for name, table in result.tables().items():
        mark = "ok" if table["exact"] else "DIFFERS"
        print(f"{name:<20} {table['points']:>3} points, CRC32 0x{table['crc32']:08X}     {mark}")
        if args.tables:
            columns = [c for c in table if c not in ("points", "crc32", "exact")]
            print("    " + "  ".join(f"{c:>16}" for c in columns))
            for row in zip(*(table[c] for c in columns), strict=True):
                print("    " + "  ".join(f"{v:>16.10g}" for v in row))
    state = "committed" if result.committed else "NOT committed"
    print(
        f"{state}: active CRC32 0x{result.active_crc32:08X} (not yet verified: "
        "ocsbench device verify with the same options)"
    )


def verify(args: argparse.Namespace) -> dict:
    """The self-test: push the calibration point, stream, compare with the Python RM."""
    config = config_from(args)  # (the input checked before the unit is touched)
    with _client(args) as dev:
        return self_test(dev, config)


def verify_held(args: argparse.Namespace) -> dict:
    """Without writing: the unit's active CRC32 is this configuration's, and its
    stream matches the model."""
    config, values = _block(args)
    expected = crc_of(values)
    with _client(args) as dev:
        info = dev.hello()
        if not info.configured or info.active_crc32 != expected:
            held = f"0x{info.active_crc32:08X}" if info.configured else "no active set"
            raise InputError(
                f"the unit holds {held}, not this configuration (CRC32 0x{expected:08X}); "
                "nothing was written: push it first"
            )
        result = compare_active(dev, config, expected)
        after = dev.hello().active_crc32
    result["ok"] = result["ok"] and after == expected
    result["active_crc32"] = f"0x{after:08X}"
    return result


def run_verify(args: argparse.Namespace) -> None:
    profile = args.wind_profile or args.reference_wind_profile
    given = [args.range_m is not None, args.wind is not None or profile is not None]
    if any(given) and not all(given):
        raise InputError(
            "--range and --wind: give both to verify a configuration, or neither for the self-test"
        )
    result = verify_held(args) if all(given) else verify(args)
    if args.json:
        print_json(result)
    else:
        what = (
            "self-test"
            if not all(given)
            else "the unit holds this configuration"
            if result["ok"]
            # (its CRC32 is the configuration's: four chosen bytes can make it so)
            else "the unit does NOT hold this configuration (its CRC32 matches, not its flight)"
        )
        print(
            f"{what}: {result['samples']} samples, max deviation "
            f"{result['max_deviation_m'] * 1000:.2f} mm "
            f"(tolerance {VERIFY_TOLERANCE_M * 1000:.0f} mm): {'ok' if result['ok'] else 'FAILED'}"
        )
    if not result["ok"]:
        raise SystemExit(1)
