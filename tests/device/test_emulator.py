"""The emulator launcher's transports: each build serves what it says, a wrong pair
is refused in one line naming the field, and QEMU's Unix-socket UART is reached by
the client and leaves nothing behind."""

from __future__ import annotations

import pytest

from device.client import DeviceClient
from device.emulator import EmulatorError, start_emulator
from device.transport import LinkError, open_link


@pytest.mark.parametrize(
    ("target", "transport", "message"),
    [
        ("host", "unix", "transport: the host build serves pty or tcp"),
        ("qemu", "pty", "transport: the qemu build serves tcp or unix"),
        ("host", "serial", "transport: 'serial' is not one of pty, tcp, unix"),
    ],
)
def test_a_transport_a_build_does_not_serve_is_refused(target, transport, message):
    with pytest.raises(EmulatorError, match=f"^{message}$"):
        start_emulator(target, transport)


def test_only_tcp_has_a_port():
    with pytest.raises(EmulatorError, match=r"^port: only the tcp transport has a port, not pty$"):
        start_emulator("host", "pty", port=4000)


@pytest.mark.parametrize(
    ("url", "message"),
    [
        ("unix://relative/uart.sock", "unix://relative/uart.sock: expected unix:///ABSOLUTE/PATH"),
        ("unix:///no/such/uart.sock", "could not connect to /no/such/uart.sock: "),
    ],
)
def test_a_unix_url_that_leads_nowhere_is_one_line(url, message):
    with pytest.raises(LinkError, match=f"^{message}") as raised:
        open_link(url)
    assert "\n" not in str(raised.value)


@pytest.mark.firmware
def test_qemu_on_a_unix_socket_answers_and_leaves_nothing():
    with start_emulator("qemu", "unix") as emu:
        assert emu.url.startswith("unix:///") and emu.folder is not None
        with DeviceClient(emu.url, timeout_s=2.0) as dev:
            assert dev.hello().board == "qemu-mps2-an385"
        folder = emu.folder
    assert not folder.exists()
