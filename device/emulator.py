"""Build and start the firmware on this machine; hand back the URL to connect to.

with start_emulator("host", "tcp") as emu:
    DeviceClient(emu.url).hello()
"""

from __future__ import annotations

import ctypes
import fcntl
import functools
import hashlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .paths import user_cache_dir

FIRMWARE = Path(__file__).parent / "firmware"
# Each target's binary, within the build folder.
BINARIES = {"host": Path("host") / "ocs-device-host", "qemu": Path("qemu") / "ocs-device.elf"}
TARGETS = tuple(BINARIES)
TRANSPORTS = ("pty", "tcp", "unix")
# What each build serves: the host build a pty or TCP; QEMU its UART on TCP, or on a
# Unix socket whose few hundred bytes of buffering are a real UART's.
SERVES = {"host": ("pty", "tcp"), "qemu": ("tcp", "unix")}
QEMU_BOARD = "mps2-an385"


class EmulatorError(RuntimeError):
    pass


# The Debian package of each tool a build needs.
DEBIAN_PACKAGE = {"g++": "g++", "make": "make", "arm-none-eabi-g++": "gcc-arm-none-eabi"}


def in_clone() -> bool:
    """The firmware's sources are a clone's (its pyproject.toml beside), not a package's."""
    return (FIRMWARE.parents[1] / "pyproject.toml").is_file()


@functools.cache
def _sources_key() -> str:
    """A digest of the packaged firmware's sources: a build of other sources (another
    version, or a reinstall whose files carry older times) is never taken for this one."""
    digest = hashlib.sha256()
    for path in sorted(FIRMWARE.rglob("*")):
        if path.is_file() and "build" not in path.relative_to(FIRMWARE).parts:
            digest.update(str(path.relative_to(FIRMWARE)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:16]


def build_dir() -> Path:
    """Where the firmware is built: in a clone its own `build/` (the tests and the
    Makefile's other targets find it there); installed, the user's cache folder, one
    per set of sources (the package's folder may be read-only)."""
    if in_clone():
        return FIRMWARE / "build"
    return user_cache_dir() / f"firmware-{_sources_key()}"


def build(target: str = "host") -> Path:
    """`make` the target's firmware (a no-op when it is up to date)."""
    if target not in TARGETS:
        raise EmulatorError(f"target: {target!r} is not one of {', '.join(TARGETS)}")
    compiler = os.environ.get("CXX", "g++") if target == "host" else "arm-none-eabi-g++"
    for tool in ("make", compiler):
        if shutil.which(tool) is None:
            raise EmulatorError(
                f"building the {target} firmware needs {tool}, which is not installed "
                f"(Debian: apt-get install {DEBIAN_PACKAGE.get(tool, tool)})"
            )
    out = build_dir()
    # One build at a time on this machine: two servers or test processes starting at
    # once would otherwise both write the binary, one while the other runs it.
    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.run(
            [
                "make",
                "-C",
                str(FIRMWARE),
                "--no-print-directory",
                target,
                f"BUILD={out}",
                # (installed: the user's compiler, whose newer warnings must not stop it;
                # in a clone, this Python generates the header again if spec.py changed)
                *([f"PYTHON={sys.executable}"] if in_clone() else ["WERROR="]),
            ],
            capture_output=True,
            text=True,
        )
    if proc.returncode != 0:
        raise EmulatorError(f"building the {target} firmware failed:\n{proc.stderr.strip()}")
    return out / BINARIES[target]


def die_with_parent() -> None:
    """In the child before exec (Linux): SIGTERM when the parent dies, however it dies
    (kill -9 included), so no emulator outlives the server or command that started it."""
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:  # not Linux: the parent's own stop() is all there is
        pass


@dataclass
class Emulator:
    """A running firmware process; `url` is what DeviceClient connects to."""

    target: str
    transport: str
    url: str
    process: subprocess.Popen = field(repr=False)
    folder: Path | None = field(default=None, repr=False)  # its own, removed at stop

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.folder is not None:
            shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def start_emulator(
    target: str = "host",
    transport: str = "pty",
    port: int = 0,
    idle_timeout_s: float | None = None,
    storage: Path | None = None,
    pairing: Path | None = None,
) -> Emulator:
    """Build if needed, start, and wait until the firmware can be connected to.
    `idle_timeout_s`: the host TCP build's idle-holder timeout instead of the spec's
    (so that a test of it need not wait a minute). `storage`: a file standing in for
    the board's flash, where the unit keeps its committed set across restarts (the
    QEMU build reaches it through semihosting). `pairing`: a file standing in for the
    board's NVS, its pairing record (host build only: the QEMU UART is a USB link with
    nothing to pair)."""
    if transport not in TRANSPORTS:
        raise EmulatorError(f"transport: {transport!r} is not one of {', '.join(TRANSPORTS)}")
    if not 0 <= port <= 65535:
        raise EmulatorError(f"port: {port} is not in 0..65535")
    if port and transport != "tcp":
        raise EmulatorError(f"port: only the tcp transport has a port, not {transport}")
    if target in SERVES and transport not in SERVES[target]:
        raise EmulatorError(f"transport: the {target} build serves {' or '.join(SERVES[target])}")
    for name, path in (("storage", storage), ("pairing", pairing)):
        if path is not None and not path.resolve().parent.is_dir():
            raise EmulatorError(f"{name}: the folder {path.resolve().parent} does not exist")
    if pairing is not None and target != "host":
        raise EmulatorError("pairing: only the host build keeps a pairing record")
    if idle_timeout_s is not None and (target, transport) != ("host", "tcp"):
        raise EmulatorError("idle_timeout_s: only the host tcp build has connections to time out")
    binary = build(target)
    if target == "qemu":
        return _start_qemu(binary, port, storage, unix=transport == "unix")
    args = [str(binary), "--pty"] if transport == "pty" else [str(binary), "--tcp", str(port)]
    if idle_timeout_s is not None:
        args.append(repr(float(idle_timeout_s)))
    if storage is not None:
        args += ["--storage", str(storage)]
    if pairing is not None:
        args += ["--pairing", str(pairing)]
    process = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=die_with_parent
    )
    stdout, stderr = process.stdout, process.stderr
    assert stdout is not None and stderr is not None  # (PIPE: both are files)
    line: list[str] = []
    reader = threading.Thread(target=lambda: line.append(stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout=10)
    url = line[0].strip() if line else ""
    if not url:
        # Its stdout closed (it exited, saying why on stderr) or it said nothing for
        # 10 s: either way it is reaped before its stderr is read, so the reason of an
        # exit is never lost to the moment between the stdout closing and the exit.
        process.kill()
        process.wait()
        err = stderr.read().strip() or "no output"
        raise EmulatorError(f"the {target} firmware did not start: {err}")
    return Emulator(target, transport, url, process)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_qemu(elf: Path, port: int, storage: Path | None, unix: bool) -> Emulator:
    """QEMU's UART0 on a TCP or a Unix-socket chardev. wait=on: the guest starts only
    once a client is connected, or what it sends first is lost; the first (probe)
    connection starts it. Semihosting is always on (the firmware reads its command line
    at boot); with `storage`, QEMU runs in its folder and the firmware is told its name."""
    if unix:  # in a private folder of its own, removed when the emulator stops
        folder = Path(tempfile.mkdtemp(prefix="ocs-qemu-"))
        path = folder / "uart.sock"
        serial, url = f"unix:{path},server=on,wait=on", f"unix://{path}"
    else:
        folder, port = None, port or _free_port()
        serial = f"tcp:127.0.0.1:{port},server=on,wait=on,nodelay=on"
        url = f"socket://127.0.0.1:{port}"
    args = [
        "qemu-system-arm",
        "-M",
        QEMU_BOARD,
        "-nographic",
        "-monitor",
        "none",
        "-serial",
        serial,
        "-semihosting-config",
        "enable=on,target=native",
        "-kernel",
        str(elf.resolve()),
    ]
    if storage is not None:
        if " " in storage.name or len(storage.name) > 90:
            raise EmulatorError(f"storage: {storage.name!r}: a name without spaces, ≤ 90 chars")
        args += ["-append", f"--storage {storage.name}"]
    cwd = storage.resolve().parent if storage is not None else None
    try:
        process = subprocess.Popen(
            args,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            cwd=cwd,
            preexec_fn=die_with_parent,
        )
    except FileNotFoundError:
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
        raise EmulatorError("qemu-system-arm is not installed (Debian: qemu-system-arm)") from None
    emulator = Emulator("qemu", "unix" if unix else "tcp", url, process, folder)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline:
        if process.poll() is not None:
            assert process.stderr is not None  # (PIPE: a file)
            err = process.stderr.read().decode(errors="replace").strip()
            emulator.stop()
            raise EmulatorError(f"qemu exited: {err}")
        try:
            _probe(path if unix else ("127.0.0.1", port))
            return emulator
        except OSError:
            time.sleep(0.05)
    emulator.stop()
    raise EmulatorError(f"qemu did not listen on {url} within 15 s")


def _probe(address: Path | tuple[str, int]) -> None:
    """One connection, closed at once: it starts a guest that waits for a client."""
    family = socket.AF_UNIX if isinstance(address, Path) else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        s.connect(str(address) if isinstance(address, Path) else address)
