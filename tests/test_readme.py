"""The README's Python example is documentation that must run."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_python_examples_in_the_readme_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    assert blocks, "the README shows the Python API"
    for block in blocks:
        namespace: dict = {}
        exec(compile(block, str(README), "exec"), namespace)
    assert namespace["result"].range_m > 11_000


def test_the_readmes_table_of_bounds_is_the_definition():
    from sim.bounds import markdown_table

    assert markdown_table() in README.read_text(encoding="utf-8"), (
        "README's bounds table is stale: paste sim.bounds.markdown_table()"
    )


def test_every_image_the_readme_shows_is_in_the_repository():
    text = README.read_text(encoding="utf-8")
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text) + re.findall(r'<img src="([^"]+)"', text)
    assert len(images) >= 3, "the README shows the dashboard's three screenshots"
    for image in images:
        path = README.parent / image
        assert path.is_file(), f"README shows {image}, which is not in the repository"
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f"{image} is not a PNG"


def test_the_readmes_model_error_table_is_what_the_study_gives():
    from sim.model_error import markdown_table, model_error

    assert markdown_table(model_error()) in README.read_text(encoding="utf-8"), (
        "README's model-error table is stale: paste `ocsbench model-error`'s table"
    )
