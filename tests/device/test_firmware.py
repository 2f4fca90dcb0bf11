"""The same suite against every firmware target: real firmware over real links."""

import math
import struct
import time

import numpy as np
import pytest

from app.resources import EXAMPLES_DIR
from app.vehicle_file import load_vehicle
from device.client import (
    CommitRefused,
    CrcMismatch,
    DeviceClient,
    DeviceError,
    DeviceRefused,
    RefusedValue,
)
from device.emulator import start_emulator
from device.params import crc_of, parameters_for
from device.spec import (
    PARAMETERS,
    PROTOCOL_VERSION,
    TABLE_CRC32,
    TABLES,
    CommitStatus,
    Nak,
    ParamStatus,
    StartMode,
)
from sim import (
    DragCurve,
    FlightConfig,
    Site,
    ThrustCurve,
    Vehicle,
    WindProfile,
    bounds,
    fly_reference,
)

AWKWARD = bytes([0x00, 0x0A, 0x0D, 0x03, 0x11, 0x13])  # NUL, LF, CR, ^C, XON, XOFF


def awkward(value: float) -> float:
    """`value` with its six low mantissa bytes replaced by bytes a tty likes to eat."""
    raw = struct.pack("<d", value)
    return struct.unpack("<d", AWKWARD + raw[6:])[0]


def test_handshake(client, emulator):
    info = client.hello()
    assert info.protocol_version == PROTOCOL_VERSION
    assert info.table_crc32 == TABLE_CRC32
    assert info.param_count == len(PARAMETERS)
    assert info.board.startswith(emulator.target)
    assert info.firmware_version


def test_every_parameter_reads_back_bit_exact_including_awkward_bytes(client):
    for p in PARAMETERS:
        if p.integer:  # a code: whole numbers, no mantissa bytes to garble
            for code in range(int(p.minimum), int(p.maximum) + 1):
                assert client.set(p.name, float(code)) == code
            continue
        base = p.default if p.default != 0.0 else 1.0
        value = awkward(base)
        assert p.accepts(value), p.name
        assert struct.pack("<d", client.set(p.name, value)) == struct.pack("<d", value)
        assert struct.pack("<d", client.get(p.name)) == struct.pack("<d", value)
        assert AWKWARD in struct.pack("<d", value)


def test_out_of_range_is_refused_and_keeps_the_old_value(client):
    client.set("pitch_rad", 0.7)
    with pytest.raises(RefusedValue) as info:
        client.set("pitch_rad", 2.0)
    assert info.value.status == ParamStatus.OUT_OF_RANGE
    assert info.value.staged == 0.7
    assert "pitch_rad: the unit refused 2.0: out of range; allowed [" in str(info.value)
    assert client.get("pitch_rad") == 0.7
    for bad in (float("nan"), float("inf")):
        with pytest.raises(RefusedValue):
            client.set("mass_kg", bad)


def test_a_code_takes_only_its_whole_numbers(client):
    client.set("reference_wind_model", 1.0)
    for bad in (0.5, 2.0, -1.0, 1.0 + 2**-52):
        with pytest.raises(RefusedValue) as info:
            client.set("reference_wind_model", bad)
        assert info.value.status == ParamStatus.OUT_OF_RANGE
        assert "allowed a whole number 0-1" in str(info.value)
        assert client.get("reference_wind_model") == 1.0


def test_commit_with_a_wrong_crc_changes_nothing(client):
    good = parameters_for(FlightConfig())
    active = client.push(good).active_crc32
    client.set("pitch_rad", 0.6)
    with pytest.raises(CrcMismatch) as info:
        client.commit(crc_of(good) ^ 1)
    assert info.value.status == CommitStatus.CRC_MISMATCH
    assert client.hello().active_crc32 == active


# Each breaks one of sim.bounds' vehicle rules with every value inside its own bounds.
IMPOSSIBLE_VEHICLES = {
    "fuel heavier than the rocket": {"fuel_mass_kg": 70.0},
    "95 % propellant": {"mass_kg": 100.0, "fuel_mass_kg": 95.0},
    "ideal speed gain of 2.8 km/s": {
        "mass_kg": 100.0,
        "fuel_mass_kg": 50.0,
        "thrust_n[0]": 1e5,
        "thrust_n[1]": 1e5,
        "thrust_time_s[1]": 2.0,
    },
    # the runaway set (its reference flight never ended), each field at its top (153 km/s)
    "the runaway set": {
        "mass_kg": 2_000.0,
        "fuel_mass_kg": 1_800.0,
        "thrust_n[0]": 1e6,
        "thrust_n[1]": 1e6,
        "thrust_time_s[1]": 120.0,
    },
    # the curves' own rules, each value inside its bounds
    "a motor with no impulse": {"thrust_n[0]": 0.0, "thrust_n[1]": 0.0},
    "a thrust curve starting after 0": {"thrust_time_s[0]": 0.5},
    "thrust times not increasing": {
        "thrust_points": 3.0,
        "thrust_time_s[2]": 1.0,
        "thrust_n[2]": 100.0,
    },
    "a thrust point past the count": {"thrust_time_s[5]": 3.0},
    "drag Mach not increasing": {"drag_points": 2.0, "drag_mach[1]": 0.0, "drag_cd[1]": 0.5},
    "a drag row past the count": {"drag_cd[1]": 0.4},
    # the wind profile's and the site's
    "wind heights not increasing": {
        "wind_points": 2.0,
        "wind_altitude_m[1]": 0.0,
        "wind_mps[1]": 5.0,
    },
    "a wind row past the count": {"wind_mps[3]": 3.0},
    "sea-level pressure at 3 km": {"site_altitude_m": 3_000.0, "ground_pressure_hpa": 1013.25},
    "a high site's pressure at sea level": {"ground_pressure_hpa": 600.0},
}


def _curve_problem(values) -> str | None:
    """What sim says of a block's curves (rows past the count must be 0) and site."""
    try:
        Site(**{k: values[k] for k in Site.model_fields})
    except ValueError as exc:
        return str(exc)
    models = {
        "thrust_curve": ThrustCurve,
        "drag_curve": DragCurve,
        "reference_wind_profile": WindProfile,
    }
    for table in TABLES:
        n = int(values[table.count])
        columns = [[values[name] for name in table.names(c)] for c, *_ in table.columns]
        if any(v != 0.0 for column in columns for v in column[n:]):
            return f"{table.name}: a row past its count"
        model = models[table.name]
        try:
            model(**dict(zip(model.model_fields, (tuple(c[:n]) for c in columns))))
        except ValueError as exc:
            return str(exc)
    return None


def _impulse(values):
    n = int(values["thrust_points"])
    t = [values[f"thrust_time_s[{i}]"] for i in range(n)]
    f = [values[f"thrust_n[{i}]"] for i in range(n)]
    return sum((t[i + 1] - t[i]) * (f[i] + f[i + 1]) / 2 for i in range(n - 1))


@pytest.mark.parametrize("change", IMPOSSIBLE_VEHICLES.values(), ids=IMPOSSIBLE_VEHICLES)
def test_a_vehicle_that_cannot_fly_cannot_become_active(client, change):
    active = client.push(parameters_for(FlightConfig())).active_crc32
    values = {**parameters_for(FlightConfig()), **change}
    assert bounds.vehicle_problem(values["mass_kg"], values["fuel_mass_kg"], _impulse(values)) or (
        _curve_problem(values)
    ), "the host refuses it too"
    for name, value in values.items():
        client.set(name, value)  # each value alone is within its bounds
    with pytest.raises(CommitRefused) as info:
        client.commit(crc_of(values))
    assert info.value.status == CommitStatus.INVALID_SET
    assert client.hello().active_crc32 == active


def test_the_fastest_vehicle_the_rules_allow_becomes_active(client):
    # Just inside the speed-gain rule: 2,000 kg, 1,000 kg of propellant, burning so
    # that the ideal gain is 1,999 m/s. The unit and sim.bounds draw the line alike.
    burn = 1_999.0 * 1_000.0 / math.log(2.0) / 1e6
    values = {
        **parameters_for(FlightConfig()),
        "mass_kg": 2_000.0,
        "fuel_mass_kg": 1_000.0,
        "thrust_n[0]": 1e6,
        "thrust_n[1]": 1e6,
        "thrust_time_s[1]": burn,
    }
    assert bounds.vehicle_problem(2_000.0, 1_000.0, _impulse(values)) is None
    for name, value in values.items():
        client.set(name, value)
    assert client.commit(crc_of(values)) == crc_of(values)


def test_push_takes_a_flight_config(client):
    config = FlightConfig(pitch_rad=0.7, wind_mps=12.0)
    result = client.push(config, target_range_m=10_500.0)
    assert result.committed
    assert result.active_crc32 == crc_of(parameters_for(config, target_range_m=10_500.0))


def test_push_is_verified(client):
    values = parameters_for(FlightConfig(pitch_rad=0.6, wind_mps=5.0), target_range_m=9_000.0)
    result = client.push(values)
    assert result.committed
    assert result.active_crc32 == crc_of(values)
    assert all(rb.exact for rb in result.readback)
    assert client.hello().configured


@pytest.mark.parametrize(
    ("wind", "model"),
    [
        (10.0, "study"),
        (22.0, "study"),
        (-2.0, "study"),
        (10.0, "relative"),
        (22.0, "relative"),
        (-8.0, "relative"),
    ],
)
def test_reference_stream_agrees_with_the_python_model(client, wind, model):
    config = FlightConfig(wind_mps=wind, wind_model=model)
    client.push(parameters_for(config))
    stream = client.stream_reference()
    samples = list(stream)
    assert [s.seq for s in samples] == list(range(len(samples)))  # contiguous
    assert stream.end.samples == len(samples)
    t = np.array([s.t_s for s in samples])
    assert np.allclose(np.diff(t), 0.01, atol=1e-12)
    reference = fly_reference(config)
    x_m, y_m = reference.positions(t)
    assert np.max(np.abs([s.x_m for s in samples] - x_m)) <= 0.1
    assert np.max(np.abs([s.y_m for s in samples] - y_m)) <= 0.1
    assert np.max(np.abs([s.f_m for s in samples] - reference.f_m_series(t))) <= 0.1
    assert stream.end.landing_range_m == pytest.approx(reference.range_m, abs=0.1)
    assert stream.end.landing_time_s == pytest.approx(reference.landing_time_s, abs=1e-3)


# The example vehicle (app/examples/): a shaped thrust curve and a Mach-dependent drag
# curve; its charge at 35 °C burns 6 % faster.
CURVES = load_vehicle(EXAMPLES_DIR / "rocket-with-curves.toml")


@pytest.mark.parametrize(
    ("wind", "model", "charge"),
    [
        (10.0, "study", None),
        (22.0, "study", 35.0),
        (-8.0, "relative", -20.0),
        (16.0, "relative", None),
    ],
)
def test_a_stream_of_a_rocket_with_curves_agrees_with_the_python_model(client, wind, model, charge):
    config = FlightConfig(
        vehicle=CURVES, wind_mps=wind, wind_model=model, charge_temperature_c=charge
    )
    result = client.push(parameters_for(config))
    tables = result.tables()
    assert tables["thrust_curve"]["points"] == 10 and tables["drag_curve"]["points"] == 11
    assert tables["thrust_curve"]["exact"] and tables["drag_curve"]["exact"]
    scale = CURVES.charge_scale(charge)
    assert tables["thrust_curve"]["thrust_time_s"][-1] == pytest.approx(1.75 / scale)
    stream = client.stream_reference()
    samples = list(stream)
    t = np.array([s.t_s for s in samples])
    reference = fly_reference(config)
    x_m, y_m = reference.positions(t)
    assert np.max(np.abs([s.x_m for s in samples] - x_m)) <= 0.1
    assert np.max(np.abs([s.y_m for s in samples] - y_m)) <= 0.1
    assert stream.end.landing_range_m == pytest.approx(reference.range_m, abs=0.1)


# A hot high site and a forecast profile: the unit computes the site's air
# on board from the three values pushed, and flies the profile as a table.
HOT_HIGH = Site(site_altitude_m=2_500.0, ground_temperature_c=35.0, ground_pressure_hpa=765.0)
FORECAST = WindProfile(
    altitudes_m=(0.0, 400.0, 1_500.0, 3_000.0, 5_000.0), winds_mps=(3.0, 9.0, 15.0, 12.0, 22.0)
)


@pytest.mark.parametrize("model", ["study", "relative"])
@pytest.mark.parametrize("vehicle", ["study", "curves"])
def test_a_stream_at_a_hot_high_site_with_a_wind_profile_agrees_with_the_python_model(
    client, model, vehicle
):
    config = FlightConfig(
        vehicle=CURVES if vehicle == "curves" else Vehicle(),
        site=HOT_HIGH,
        wind_profile=FORECAST,
        wind_model=model,
    )
    result = client.push(parameters_for(config))
    tables = result.tables()
    assert tables["reference_wind_profile"]["points"] == 5
    assert tables["reference_wind_profile"]["wind_mps"] == list(FORECAST.winds_mps)
    assert client.get("ground_pressure_hpa") == 765.0
    stream = client.stream_reference()
    samples = list(stream)
    t = np.array([s.t_s for s in samples])
    reference = fly_reference(config)
    x_m, y_m = reference.positions(t)
    assert np.max(np.abs([s.x_m for s in samples] - x_m)) <= 0.1
    assert np.max(np.abs([s.y_m for s in samples] - y_m)) <= 0.1
    assert stream.end.landing_range_m == pytest.approx(reference.range_m, abs=0.1)
    # The air and the wind matter: the standard site's stream lands elsewhere.
    assert abs(reference.range_m - fly_reference(FlightConfig(wind_model=model)).range_m) > 300


def test_parameters_are_busy_while_streaming_and_stop_ends_the_stream(client):
    client.push(parameters_for(FlightConfig()))
    stream = iter(client.stream_reference())
    next(stream)
    with pytest.raises(RefusedValue) as info:
        client.set("pitch_rad", 0.5)
    assert info.value.status == ParamStatus.BUSY
    assert client.stop() > 0
    assert client.set("pitch_rad", 0.5) == 0.5


def test_start_before_any_commit_is_refused(fresh_emulator):
    with DeviceClient(fresh_emulator.url) as dev:
        assert not dev.hello().configured
        with pytest.raises(DeviceRefused) as info:
            dev.stream_reference()
        assert info.value.reason == Nak.NOT_CONFIGURED


def test_device_killed_mid_stream_is_a_clear_error(fresh_emulator):
    with DeviceClient(fresh_emulator.url) as dev:
        dev.push(parameters_for(FlightConfig()))
        # Paced at 100 Hz the flight takes a minute: the kill lands mid-stream.
        stream = iter(dev.stream_reference(StartMode.PACED, sample_timeout_s=1.0))
        next(stream)
        fresh_emulator.process.kill()
        fresh_emulator.process.wait()
        with pytest.raises(DeviceError, match=r"link lost|stalled"):
            for _ in stream:
                pass


def test_paced_stream_follows_the_device_clock(client):
    client.push(parameters_for(FlightConfig()))
    stream = iter(client.stream_reference(StartMode.PACED))
    start = time.monotonic()
    samples = [next(stream) for _ in range(31)]
    elapsed = time.monotonic() - start
    client.stop()
    assert samples[-1].t_s == pytest.approx(0.30)
    # 30 periods of 10 ms: well above what a FAST stream takes (< 1 ms for 31 samples).
    assert elapsed > 0.2


@pytest.mark.parametrize(
    ("model", "vehicle", "weather"),
    [
        ("study", None, False),
        ("relative", None, False),
        ("study", CURVES, False),
        ("relative", CURVES, False),
        ("study", None, True),
        ("relative", CURVES, True),
    ],
)
@pytest.mark.firmware
def test_host_and_cortex_m3_builds_produce_bit_identical_samples(model, vehicle, weather):
    config = FlightConfig(
        wind_mps=16.0, pitch_rad=0.9, wind_model=model, vehicle=vehicle or Vehicle()
    )
    if weather:  # a hot high site and a forecast profile: the air computed on board
        config = config.model_copy(update={"site": HOT_HIGH, "wind_profile": FORECAST})
    streams = []
    for target in ("host", "qemu"):
        with start_emulator(target, "tcp") as emu, DeviceClient(emu.url, timeout_s=1.0) as dev:
            dev.push(parameters_for(config))
            stream = dev.stream_reference(sample_timeout_s=5.0)
            samples = list(stream)
            streams.append(
                (
                    b"".join(struct.pack("<4d", s.t_s, s.x_m, s.y_m, s.f_m) for s in samples),
                    struct.pack("<2d", stream.end.landing_time_s, stream.end.landing_range_m),
                )
            )
    assert len(streams[0][0]) > 100_000
    assert streams[0] == streams[1]


def test_spy_url_dumps_the_traffic(tmp_path):
    dump = tmp_path / "traffic.txt"
    with (
        start_emulator("host", "pty") as emu,
        DeviceClient(f"spy://{emu.url}?file={dump}") as dev,
    ):
        assert dev.hello().board == "host-pty"
    text = dump.read_text()
    assert "TX" in text.upper() and "RX" in text.upper()
