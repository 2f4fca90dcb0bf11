"""Every numeric option of every command, given values outside its range, nan,
inf, letters (and an unreachable target): one line on standard error that names
the option, exit status 2, no traceback. In-process (`main()`): a subprocess per
case would take minutes."""

from __future__ import annotations

import argparse

import pytest

from app.cli import build_parser, main
from app.cli.options import number

# A valid command line for each command; the option under test is appended (last wins).
BASE = {
    ("simulate",): [],
    ("table2",): [],
    ("pitch",): ["--range", "11000", "--wind", "10"],
    ("calibrate",): [],
    ("device", "emulate"): [],
    ("device", "list"): [],
    ("device", "push"): ["--port", "socket://127.0.0.1:1", "--range", "11000", "--wind", "10"],
    ("device", "verify"): ["--port", "socket://127.0.0.1:1"],
    ("device", "pair"): ["--port", "socket://127.0.0.1:1"],
    ("serve",): [],
    ("hil",): ["--port", "socket://127.0.0.1:1"],
    ("montecarlo",): [],
    ("tune",): ["--flights", "50", "--map-points", "2", "2", "--candidates", "5", "--workers", "1"],
    ("bench",): [],
    ("model-error",): [],
}
BAD = ["-1e9", "1e9", "nan", "inf", "-inf", "abc", "1.5.2"]


def numeric_options():
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, sub in commands.choices.items():
        nested = [a for a in sub._actions if isinstance(a, argparse._SubParsersAction)]
        for subname, p in nested[0].choices.items() if nested else [(None, sub)]:
            for action in p._actions:
                numeric = action.type is not None and action.type.__name__ in (
                    "number",
                    "whole number",
                    "count",
                    "int",
                    "float",
                )
                if action.option_strings and numeric:
                    command = (name, subname) if subname else (name,)
                    yield command, action.option_strings[0], action.type


CASES = [(cmd, opt, bad) for cmd, opt, _ in numeric_options() for bad in BAD]


def test_every_numeric_option_is_checked_and_bounded():
    options = list(numeric_options())
    assert len(options) >= 30 and set(BASE) >= {cmd for cmd, _, _ in options}
    unbounded = [(cmd, opt) for cmd, opt, kind in options if kind in (number, int, float)]
    assert not unbounded, f"options without bounds: {unbounded}"


@pytest.mark.parametrize(("command", "option", "value"), CASES)
def test_a_bad_value_is_one_line_naming_the_option(capsys, command, option, value):
    argv = [*command, *BASE[command], f"{option}={value}"]
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, (argv, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert option in err, err


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["calibrate", "--target-range", "99999"], "--target-range"),
        (["pitch", "--range", "40000", "--wind", "10"], "beyond reach"),
        (
            ["device", "push", "--port", "socket://127.0.0.1:1", "--range", "40000", "--wind", "1"],
            "beyond reach",
        ),
    ],
)
def test_an_unreachable_target_is_one_line(capsys, argv, option):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and option in err and "Traceback" not in err
