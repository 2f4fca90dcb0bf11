"""The published API description as JSON Schema reads it.

pydantic writes a bound it applies after a validator of its own (every `Real` has
one: finite, not subnormal) under its own names, `ge`/`gt`/`le`/`lt`, which JSON
Schema, Swagger UI, generated clients and schemathesis ignore: 80 bounded request
fields read as unbounded. They are renamed here, once, for the whole description.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI

JSON_SCHEMA_BOUNDS = {
    "ge": "minimum",
    "gt": "exclusiveMinimum",
    "le": "maximum",
    "lt": "exclusiveMaximum",
}
_NAMED = {
    "properties",
    "patternProperties",
    "$defs",
    "definitions",
    "schemas",
    "paths",
    "responses",
    "examples",
    "headers",
    "content",
}  # (maps of names)


def standard_bounds(node: Any, names: bool = False) -> Any:
    """`node` with pydantic's bound keys as JSON Schema's; the keys of a map of names
    (a model's properties, the components) are names, never renamed."""
    if isinstance(node, list):
        return [standard_bounds(item) for item in node]
    if not isinstance(node, dict):
        return node
    out = {}
    integer = not names and node.get("type") == "integer"
    for key, value in node.items():
        renamed = key if names else JSON_SCHEMA_BOUNDS.get(key, key)
        if integer and renamed in JSON_SCHEMA_BOUNDS.values() and isinstance(value, float):
            value = int(value)  # (an integer's bound, written 1.0 by pydantic)
        out[renamed] = standard_bounds(value, names=not names and key in _NAMED)
    return out


def install(app: FastAPI) -> None:
    """app.openapi(): FastAPI's description, its bounds renamed, built once."""

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            app.openapi_schema = standard_bounds(FastAPI.openapi(app))
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
