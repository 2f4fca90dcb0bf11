"""Bad input as one line that names the field and what is allowed."""

from __future__ import annotations

from pydantic import ValidationError


class InputError(ValueError):
    """A user-facing input problem; the CLI prints it and exits with status 2."""


def describe_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """The first problem of a pydantic error, as `field: what is allowed (got value)`."""
    return describe_errors(exc.errors(), prefix)


def describe_errors(errors, prefix: str = "", skip_locations: tuple[str, ...] = ()) -> str:
    """One line for a list of pydantic error dicts (the first, and how many more)."""
    err = errors[0]
    field = ".".join(str(part) for part in err["loc"] if part not in skip_locations)
    message = err["msg"]
    if err["type"] == "value_error":
        message = message.removeprefix("Value error, ")
    elif err["type"] == "extra_forbidden":
        message = "unknown field"
    else:
        message = message[0].lower() + message[1:]
    got = "" if err["type"] in ("value_error", "missing") else f" (got {err.get('input')!r})"
    where = ".".join(part for part in (prefix, field) if part)
    more = len(errors) - 1
    tail = f" [+{more} more]" if more else ""
    return f"{where}: {message}{got}{tail}" if where else f"{message}{got}{tail}"
