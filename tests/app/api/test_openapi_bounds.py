"""Every bound the API enforces is in /openapi.json as JSON Schema writes it
(minimum, maximum, exclusive ones), and every bound published there is the one the
model enforces: checked field by field against the model, at and beyond each bound."""

from __future__ import annotations

import json
import math
from typing import Annotated, Any

import pydantic
import pytest
from pydantic import BaseModel, TypeAdapter

import app.api  # noqa: F401  (every request model defined)
from app.main import create_app
from app.settings import Settings

KEYS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def _models() -> dict[str, type[BaseModel]]:
    found, todo = {}, list(BaseModel.__subclasses__())
    while todo:
        model = todo.pop()
        todo += model.__subclasses__()
        if model.__module__.split(".")[0] in ("app", "sim", "device"):
            found.setdefault(model.__name__, model)
    return found


@pytest.fixture(scope="module")
def schema(tmp_path_factory):
    db = tmp_path_factory.mktemp("openapi") / "db"
    return create_app(Settings(database_url=f"sqlite:///{db}", scene=False)).openapi()


def bounded_properties(schema) -> list[tuple[str, str, dict[str, Any], bool]]:
    """(model, field, its bounds, integer) of every bounded property in the components."""
    out = []
    for name, component in schema["components"]["schemas"].items():
        for field, prop in component.get("properties", {}).items():
            for variant in [prop, *prop.get("anyOf", [])]:
                bounds = {k: variant[k] for k in KEYS if k in variant}
                if bounds:
                    out.append((name, field, bounds, variant.get("type") == "integer"))
    return out


def test_no_bound_is_published_under_pydantic_s_own_names(schema):
    text = json.dumps(schema)
    for key in ("ge", "gt", "le", "lt"):
        assert f'"{key}":' not in text


def test_the_published_bounds_are_the_enforced_ones(schema):
    models = _models()
    checked = 0
    for model_name, field, bounds, integer in bounded_properties(schema):
        model = models.get(model_name.removesuffix("-Input").removesuffix("-Output"))
        assert model is not None, f"no model for component {model_name}"
        info = model.model_fields[field]
        kind = Annotated[info.annotation, *info.metadata] if info.metadata else info.annotation
        adapter = TypeAdapter(kind)

        def accepts(value, adapter=adapter) -> bool:
            try:
                adapter.validate_python(value)
                return True
            except pydantic.ValidationError:
                return False

        def beyond(limit, direction: int, integer=integer):
            if integer:
                return int(limit) + direction
            return math.nextafter(limit, math.inf * direction) if limit else 1e-300 * direction

        where = f"{model_name}.{field}"
        for key, limit in bounds.items():
            value = int(limit) if integer else float(limit)
            if key == "minimum":
                assert accepts(value) and not accepts(beyond(value, -1)), where
            elif key == "maximum":
                assert accepts(value) and not accepts(beyond(value, +1)), where
            elif key == "exclusiveMinimum":
                assert not accepts(value) and accepts(beyond(value, +1)), where
            else:
                assert not accepts(value) and accepts(beyond(value, -1)), where
            checked += 1
    assert checked >= 80  # (the request fields and what they nest)
