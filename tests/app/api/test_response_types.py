"""Every answer is typed at every depth: no response schema holds a free-form
object (a `dict[str, Any]`), so the OpenAPI documents each field and
schemathesis checks it."""

from app.main import create_app
from app.settings import Settings


def free_form_objects(schema, components, path, seen, found):
    if isinstance(schema, list):
        for i, item in enumerate(schema):
            free_form_objects(item, components, f"{path}[{i}]", seen, found)
        return
    if not isinstance(schema, dict):
        return
    ref = schema.get("$ref")
    if ref is not None:
        name = ref.rsplit("/", 1)[-1]
        if name not in seen:
            seen.add(name)
            free_form_objects(components[name], components, name, seen, found)
        return
    untyped_map = not schema.get("type") and "additionalProperties" in schema
    if schema.get("type") == "object" or untyped_map:
        extra = schema.get("additionalProperties", True)
        if not schema.get("properties") and (extra is True or extra == {}):
            found.append(path)
    if schema == {} and path.endswith(("schema", "items")):
        found.append(path)  # anything at all
    for key, value in schema.items():
        if key in (
            "properties",
            "items",
            "anyOf",
            "oneOf",
            "allOf",
            "additionalProperties",
            "prefixItems",
        ):
            if key == "properties":
                for name, sub in value.items():
                    free_form_objects(sub, components, f"{path}.{name}", seen, found)
            else:
                free_form_objects(value, components, f"{path}.{key}", seen, found)


def test_no_response_schema_is_a_free_form_object(tmp_path):
    app = create_app(Settings(database_url=f"sqlite:///{tmp_path}/db"))
    spec = app.openapi()
    components = spec["components"]["schemas"]
    found, operations = [], 0
    for route, methods in spec["paths"].items():
        for method, op in methods.items():
            operations += 1
            for code, response in op["responses"].items():
                for media in response.get("content", {}).values():
                    where = f"{method.upper()} {route} {code}"
                    free_form_objects(media.get("schema", {}), components, where, set(), found)
    assert operations >= 25
    assert not found, f"free-form objects in responses: {found}"


def test_the_checker_finds_a_free_form_object():
    found = []
    components = {"Run": {"type": "object", "properties": {"summary": {"type": "object"}}}}
    free_form_objects({"$ref": "#/components/schemas/Run"}, components, "x", set(), found)
    assert found == ["Run.summary"]
