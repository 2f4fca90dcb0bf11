"""Bad input as one line that names the field and what is allowed."""

from __future__ import annotations

from pydantic import ValidationError

from sim.bounds import limit_text


class InputError(ValueError):
    """A user-facing input problem; the CLI prints it and exits with status 2."""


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
    if err["type"] == "json_invalid":  # (its location is the offset in the body)
        at = err["loc"][-1] if err["loc"] else None
        why = (err.get("ctx") or {}).get("error")
        where = f" at character {at}" if isinstance(at, int) else ""
        return f"body: not valid JSON{where}" + (f" ({why[0].lower()}{why[1:]})" if why else "")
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
    where = ".".join(part for part in (prefix, field) if part)
    return f"{where}: {message}{got}" if where else f"{message}{got}"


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
