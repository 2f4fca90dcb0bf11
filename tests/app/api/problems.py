"""What every refused request's answer says at its fields (ErrorBody.errors)."""

from __future__ import annotations


def named_fields(line: str) -> list[str]:
    """The fields a one-line message names first ("a, b: …" -> ["a", "b"])."""
    return line.split(":")[0].split(", ")


def assert_at_fields(answer, message: str) -> None:
    """The answer's `errors` put its problem at the fields `message` names, each with
    the rest of the message and not the field's name (the page writes it under the
    field, in its own words)."""
    errors = answer.json()["errors"]
    fields = named_fields(message)
    assert [e["field"] for e in errors][: len(fields)] == fields, errors
    rest = message.split(":", 1)[1].strip()
    for e in errors[: len(fields)]:
        assert rest in e["message"] and not e["message"].startswith(f"{e['field']}:"), errors
