"""The Cortex-M3 build: its size and the instruction count of one RM step are
reported by `make -C device/firmware size icount`; these tests keep both working."""

import re
import subprocess

from device.emulator import FIRMWARE


def make(*targets: str) -> str:
    proc = subprocess.run(
        ["make", "-C", str(FIRMWARE), "--no-print-directory", *targets],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_size_report_and_no_heap():
    out = make("size")
    text, _data, bss = (int(v) for v in re.search(r"\n\s*(\d+)\s+(\d+)\s+(\d+)", out).groups())
    assert 0 < text < 64 * 1024 and bss < 8 * 1024
    linked = (FIRMWARE / "build" / "qemu" / "ocs-device.map").read_text()
    assert not re.search(r"\b_?malloc(_r)?\b|\b_sbrk\b", linked), "the firmware must not allocate"


def test_instruction_count_of_one_rm_step_is_measured():
    out = make("icount")
    match = re.search(r"rm_steps=(\d+) rm_step_instructions=(\d+)", out)
    assert match, out
    steps, instructions = (int(g) for g in match.groups())
    assert steps == 5922  # the calibration flight at 10 ms: 5,923 samples
    assert instructions > 1_000
