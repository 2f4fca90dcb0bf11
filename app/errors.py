"""Bad input as one line that names the field and what is allowed, and as the list of
problems each at its field (the page marks the field a problem names)."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from pydantic import ValidationError

from sim.bounds import limit_text


class InputError(ValueError):
    """A user-facing input problem; the CLI prints it and exits with status 2."""


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a request: `field` its path in the request ("wind_mps",
    "dispersion.flights"; "" for the request as a whole), `message` what is wrong and
    what is allowed, without the field's name."""

    field: str
    message: str

    def line(self) -> str:
        return f"{self.field}: {self.message}" if self.field else self.message


def line_of(problems: list[Problem]) -> str:
    """The one line of a list of problems: the first three, and how many more."""
    more = len(problems) - 3
    return "; ".join(p.line() for p in problems[:3]) + (f"; and {more} more" if more > 0 else "")


class InvalidFields(InputError):
    """Input a request may not have (an API 422): every problem names its field."""

    def __init__(self, problems: Iterable[Problem], line: str | None = None) -> None:
        self.problems = list(problems)
        super().__init__(line or line_of(self.problems))

    @classmethod
    def at(cls, field: str, message: str) -> InvalidFields:
        return cls([Problem(field, message)])

    @classmethod
    def of(cls, exc: ValidationError, renamed: Mapping[str, str] | None = None) -> InvalidFields:
        """A model's validation error, its fields as the request names them (`renamed`:
        the model's name of a field -> the request's)."""
        return cls(problems_of(exc.errors(), renamed=renamed), describe_validation_error(exc))


class StoredFields(InvalidFields):
    """A stored configuration whose values today's rules refuse (an API 409): it is
    edited and saved again before it is flown or pushed; `problems` name its fields."""

    def __init__(self, config_id: int, refused: InvalidFields) -> None:
        super().__init__(
            refused.problems,
            f"configuration {config_id} was saved with a value outside today's bounds "
            f"({refused}): edit and save it",
        )


# A model's rule between its fields has no location of its own: its message names them
# first, as every message here does ("wind_mps, wind_profile_file: give one of them").
_NAMED = re.compile(
    r"(?P<fields>[a-z][a-z0-9_]*(?:(?:, | or )[a-z][a-z0-9_]*)*): (?P<message>.+)", re.DOTALL
)


def problems_of(
    errors, skip_locations: tuple[str, ...] = (), renamed: Mapping[str, str] | None = None
) -> list[Problem]:
    """Every problem of a list of pydantic error dicts, at its field."""
    out = []
    for err in errors:
        field, message = _field_and_message(err, skip_locations)
        fields = [field]
        named = _NAMED.fullmatch(message) if err["type"] == "value_error" else None
        if named:  # a rule between fields ("a, b: message"): at each field it names
            names = re.split(", | or ", named["fields"])
            fields = [".".join(part for part in (field, name) if part) for name in names]
            message = named["message"]
        for at in fields:
            head, _, rest = at.partition(".")
            if renamed and head in renamed:
                at = ".".join(part for part in (renamed[head], rest) if part)
            out.append(Problem(at, message))
    return out


def describe_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """The first problem of a pydantic error, as `field: what is allowed (got value)`."""
    return describe_errors(exc.errors(), prefix)


def describe_errors(errors, prefix: str = "", skip_locations: tuple[str, ...] = ()) -> str:
    """One line for a list of pydantic error dicts: every problem, first one first,
    joined by "; " (the first three, and how many more)."""
    parts = [_describe(err, prefix, skip_locations) for err in errors[:3]]
    more = len(errors) - len(parts)
    return "; ".join(parts) + (f"; and {more} more" if more else "")


def _describe(err, prefix: str, skip_locations: tuple[str, ...]) -> str:
    field, message = _field_and_message(err, skip_locations)
    where = ".".join(part for part in (prefix, field) if part)
    return f"{where}: {message}" if where else message


def _field_and_message(err, skip_locations: tuple[str, ...]) -> tuple[str, str]:
    if err["type"] == "json_invalid":  # (its location is the offset in the body)
        at = err["loc"][-1] if err["loc"] else None
        why = (err.get("ctx") or {}).get("error")
        where = f" at character {at}" if isinstance(at, int) else ""
        return "body", f"not valid JSON{where}" + (f" ({why[0].lower()}{why[1:]})" if why else "")
    field = ".".join(str(part) for part in err["loc"] if part not in skip_locations)
    message = err["msg"]
    if err["type"] == "value_error":
        message = message.removeprefix("Value error, ")
    elif err["type"] == "extra_forbidden":
        message = "unknown field"
    elif (bound := _bound(err)) is not None:
        message = bound
    else:
        message = message[0].lower() + message[1:]
    got = (
        "" if err["type"] in ("value_error", "missing") else f" (got {_excerpt(err.get('input'))})"
    )
    return field, f"{message}{got}"


# A bound's error type: the context key of its limit, and its words.
_BOUNDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "greater than or equal to"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "less than or equal to"),
}


def _bound(err) -> str | None:
    """A bound's message with its limit as the check uses it: six figures when they
    are exact (100000, not 100000.0), else every figure (gamma0's 85 degrees in rad)."""
    key, words = _BOUNDS.get(err["type"], (None, ""))
    limit = err.get("ctx", {}).get(key)
    return f"input should be {words} {limit_text(limit)}" if isinstance(limit, float) else None


def _excerpt(value, limit: int = 40) -> str:
    """The input, as quoted in an error: at most `limit` characters of it."""
    text = repr(value)
    return text if len(text) <= limit else f"{text[:limit]}… ({len(text):,} characters)"
