import pytest
from pydantic import ValidationError

from app.errors import describe_validation_error
from app.settings import Settings


def test_defaults():
    s = Settings(_env_file=None)
    assert (s.host, s.port, s.token, s.device_url) == ("127.0.0.1", 8000, None, None)
    assert s.database_url.startswith("sqlite:///") and s.loopback


def test_environment_and_dotenv(tmp_path, monkeypatch):
    env = tmp_path / ".env"
    env.write_text("OCS_PORT=9100\nOCS_DEVICE_URL=socket://127.0.0.1:3333\n")
    monkeypatch.setenv("OCS_HOST", "0.0.0.0")
    s = Settings(_env_file=env)
    assert (s.host, s.port, s.device_url) == ("0.0.0.0", 9100, "socket://127.0.0.1:3333")
    assert not s.loopback


@pytest.mark.parametrize("host", ["127.0.0.1", "127.1.2.3", "::1", "localhost"])
def test_loopback_addresses(host):
    assert Settings(_env_file=None, host=host).loopback


def test_only_sqlite_urls(monkeypatch):
    monkeypatch.setenv("OCS_DATABASE_URL", "postgresql://db/ocs")
    with pytest.raises(ValidationError, match="OCS_DATABASE_URL must be sqlite"):
        Settings(_env_file=None)


def test_a_short_token_is_refused():
    with pytest.raises(ValidationError, match="token"):
        Settings(_env_file=None, token="short")


def test_the_device_key_file_is_checked_when_the_server_starts(tmp_path, monkeypatch):
    from device.pairing import new_key_file

    key = tmp_path / "unit.key"
    new_key_file(key)
    monkeypatch.setenv("OCS_DEVICE_KEY_FILE", str(key))
    assert len(Settings(_env_file=None).device_key()) == 32
    key.chmod(0o640)
    with pytest.raises(ValidationError, match=r"OCS_DEVICE_KEY_FILE: key file .*`chmod 600"):
        Settings(_env_file=None)
    monkeypatch.setenv("OCS_DEVICE_KEY_FILE", str(tmp_path / "none"))
    with pytest.raises(ValidationError, match="no such file"):
        Settings(_env_file=None)


def test_an_empty_vehicle_file_is_the_studys_vehicle(monkeypatch):
    from sim import CorrectionLoop, Vehicle

    monkeypatch.setenv("OCS_VEHICLE_FILE", "")
    settings = Settings()
    assert settings.vehicle_file is None and settings.rocket().vehicle == Vehicle()
    assert settings.rocket().loop == CorrectionLoop() and not settings.rocket().has_loop


@pytest.mark.parametrize(
    ("given", "words"),
    [
        ({"mdns_s": 20}, "mdns_s: must be in [0, 10] s (got 20)"),
        ({"max_study_flights": 0}, "max_study_flights: must be at least 1 (got 0)"),
        ({"port": 0}, "port: must be in [1, 65535] (got 0)"),
        ({"max_body_bytes": 512}, "max_body_bytes: must be in [1024, 67108864] bytes (got 512)"),
    ],
)
def test_a_setting_beyond_its_bound_is_refused_in_the_bounds_words(given, words):
    """The settings' limits are Bounds too: the same words as the API and the CLI."""
    with pytest.raises(ValidationError) as refused:
        Settings(**given)
    assert describe_validation_error(refused.value) == words
