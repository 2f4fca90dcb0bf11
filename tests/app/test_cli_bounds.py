"""Every command-line option that sets a bounded field refuses exactly what the field
refuses (the API's request models and the unit's table take theirs from the same
definition), and says so in the bound's words; every other number an option takes
has its own bound, listed here."""

from __future__ import annotations

import argparse
import math
from typing import Annotated

import pytest
from pydantic import TypeAdapter, ValidationError

from app.cli import build_parser
from app.errors import describe_validation_error
from device.spec import Param

# Options whose bound is the command line's own (nothing else takes these values).
OWN = {
    ("bench", "--repeat"),
    ("bench", "--realtime-s"),
    ("device emulate", "--port"),
    ("device list", "--mdns-s"),
    ("montecarlo", "--workers"),
    ("tune", "--workers"),
    ("hil", "--speed"),
    ("hil", "--rate"),  # the sample period's bound, as a rate
}


def _options():
    """(command, option, its argparse type) of every option with a bounded type."""

    def walk(parser: argparse.ArgumentParser, command: str):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    yield from walk(sub, f"{command} {name}".strip())
            elif hasattr(action.type, "bound"):
                yield command, action.option_strings[-1], action.type

    return list(walk(build_parser(), ""))


OPTIONS = _options()


def _probes(bound):
    """The ends, just inside and just beyond each, and a middle."""
    values = []
    for end in (bound.low, bound.high):
        if math.isfinite(end):
            step = 1 if bound.integer else max(abs(end), 1.0) * 1e-9
            values += [end - step, end, end + step]
    if all(math.isfinite(e) for e in (bound.low, bound.high)):
        values.append((bound.low + bound.high) / 2)
    return [round(v) if bound.integer else v for v in values]


def _field_accepts(model, name: str, value: float) -> bool:
    info = model.model_fields[name]
    adapter = TypeAdapter(Annotated[info.annotation, *info.metadata])
    try:
        adapter.validate_python(value)
    except ValidationError:
        return False
    return True


def test_the_options_are_found_and_each_has_a_source_or_is_the_command_lines_own():
    assert len(OPTIONS) > 40
    unexplained = {(c, o) for c, o, t in OPTIONS if t.source is None} - OWN
    assert not unexplained, f"options with a bound typed by hand: {sorted(unexplained)}"


SOURCED = [o for o in OPTIONS if o[2].source is not None]


@pytest.mark.parametrize(("command", "option", "kind"), SOURCED, ids=[c + o for c, o, _ in SOURCED])
def test_an_option_refuses_exactly_what_its_field_refuses(command, option, kind):
    source = kind.source
    for value in _probes(kind.bound):
        text = str(value)
        try:
            kind(text)
            taken = True
        except argparse.ArgumentTypeError as exc:
            taken = False
            assert str(exc) == kind.bound.refusal(text)  # the bound's own words
        if isinstance(source, Param):
            assert taken == source.accepts(value), (option, value)
        else:
            model, name, scale = source
            given = int(value) if kind.bound.integer else value / scale
            assert taken == _field_accepts(model, name, given), (option, value)


@pytest.mark.parametrize(("command", "option", "kind"), SOURCED, ids=[c + o for c, o, _ in SOURCED])
def test_an_option_and_its_field_refuse_in_the_same_words(command, option, kind):
    """What the command line says of a value beyond the bound is what the API says of
    it in the field (app.errors' line: 'field: must be in [a, b] unit (got v)')."""
    source = kind.source
    if isinstance(source, Param) or source[2] != 1.0:
        return  # (a unit parameter; an option in other units: degrees for radians)
    model, name, _ = source
    info = model.model_fields[name]
    adapter = TypeAdapter(Annotated[info.annotation, *info.metadata])
    for value in _probes(kind.bound):
        if kind.bound.accepts(value):
            continue
        with pytest.raises(argparse.ArgumentTypeError) as said:
            kind(repr(value))
        with pytest.raises(ValidationError) as refused:
            adapter.validate_python(value)
        assert describe_validation_error(refused.value) == str(said.value), (option, value)


def test_the_words_name_the_options_units():
    pitch = next(t for c, o, t in OPTIONS if (c, o) == ("simulate", "--pitch-deg"))
    assert pitch.bound.refusal("95") == "must be in [1, 85] deg (got 95)"
