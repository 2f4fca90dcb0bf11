"""The dashboard's JS against what it reaches into, without a browser: every element id
it looks up is in its page (of the kind it says), and every answer type in api.js
names its OpenAPI schema and properties that schema has. (`make lint` type-checks the
JS itself: tsc reads these JSDoc types.)"""

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from app.main import create_app
from app.settings import Settings

STATIC = Path(__file__).resolve().parents[2] / "app" / "static"
JS = STATIC / "js"
# The class an id is looked up as ($(id, HTMLInputElement)) -> its tags.
TAGS = {
    "HTMLAnchorElement": {"a"},
    "HTMLButtonElement": {"button"},
    "HTMLDetailsElement": {"details"},
    "HTMLDialogElement": {"dialog"},
    "HTMLIFrameElement": {"iframe"},
    "HTMLInputElement": {"input"},
    "HTMLProgressElement": {"progress"},
    "HTMLSelectElement": {"select"},
    "HTMLTextAreaElement": {"textarea"},
}
FIELDS = {"input", "select", "textarea"}
# A literal id looked up: $("x"), $("x", Kind), field("x"), show("x", ...), a number
# read from field "x", a status line "x" of guarded(); each form's [id, label] (fields.js).
LOOKUPS = [
    (re.compile(r'\$\("([^"]+)"(?:,\s*(\w+))?\)'), None),
    (re.compile(r'\bfield\("([^"]+)"\)()'), "field"),
    (re.compile(r'\bshow\("([^"]+)"()'), None),
    (re.compile(r'\b(?:readNumber|requireNumber)(?:\(|,\s*)"([^"]+)"()'), "field"),
    (re.compile(r'\bguarded\([^,()]*(?:\([^()]*\))?,\s*"([^"]+)"()'), None),
    (re.compile(r'^\s+"?[\w.]+"?: \["([^"$]+)", "[^"]*"\]()', re.M), "field"),
]


class _Ids(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = {}

    def handle_starttag(self, tag, attrs):
        ident = dict(attrs).get("id")
        if ident:
            self.tags[ident] = tag


def page_ids(page):
    parser = _Ids()
    parser.feed((STATIC / page).read_text())
    return parser.tags


def lookups(path):
    text = path.read_text()
    for pattern, kind in LOOKUPS:
        for match in pattern.finditer(text):
            line = text.count("\n", 0, match.start()) + 1
            yield match.group(1), kind or match.group(2) or None, f"{path.name}:{line}"


def test_every_id_the_js_looks_up_is_in_its_page():
    pages = {"index.html": page_ids("index.html"), "record.html": page_ids("record.html")}
    found, problems = 0, []
    for path in sorted(JS.glob("*.js")):
        tags = pages["record.html" if path.name == "record.js" else "index.html"]
        for ident, kind, where in lookups(path):
            found += 1
            tag = tags.get(ident)
            if tag is None:
                problems.append(f"{where}: #{ident} is in no element of its page")
            elif kind == "field" and tag not in FIELDS:
                problems.append(f"{where}: #{ident} is a <{tag}>, not a form field")
            elif kind in TAGS and tag not in TAGS[kind]:
                problems.append(f"{where}: #{ident} is a <{tag}>, looked up as {kind}")
            elif kind not in (None, "field", *TAGS):
                problems.append(f"{where}: #{ident} looked up as {kind}, unknown here")
    assert found > 150  # (the patterns still find the lookups)
    assert not problems, "\n".join(problems)


TYPEDEF = re.compile(r"@typedef \{object\} (\w+)\n((?: \* @property .*\n)*)")
PROPERTY = re.compile(r"@property \{[^}]*\} (\w+)")


def answer_types():
    text = (JS / "api.js").read_text()
    section = text[text.index("// ---- the server's answers") :]
    return {name: PROPERTY.findall(body) for name, body in TYPEDEF.findall(section)}


@pytest.fixture(scope="module")
def schemas(tmp_path_factory):
    db = tmp_path_factory.mktemp("openapi") / "db"
    return create_app(Settings(database_url=f"sqlite:///{db}")).openapi()["components"]["schemas"]


def test_every_answer_type_is_its_schema(schemas):
    types = answer_types()
    assert len(types) > 20  # (the pattern still finds them)
    problems = []
    for name, properties in types.items():
        if name not in schemas:
            problems.append(f"{name}: no such schema")
            continue
        known = schemas[name].get("properties", {})
        problems += [f"{name}.{p}: not in the schema" for p in properties if p not in known]
    assert not problems, "\n".join(problems)
