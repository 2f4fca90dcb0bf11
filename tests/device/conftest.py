import pytest

from device.client import DeviceClient
from device.emulator import start_emulator

# Every firmware target that runs here, over each of its transports.
TARGETS = [("host", "pty"), ("host", "tcp"), ("qemu", "tcp")]


@pytest.fixture(scope="module", params=TARGETS, ids=[f"{t}-{tr}" for t, tr in TARGETS])
def emulator(request):
    target, transport = request.param
    with start_emulator(target, transport) as emu:
        yield emu


@pytest.fixture
def client(emulator):
    with DeviceClient(emulator.url) as dev:
        yield dev


@pytest.fixture
def fresh_emulator(request):
    """A device just booted (nothing committed yet)."""
    with start_emulator("host", "tcp") as emu:
        yield emu
