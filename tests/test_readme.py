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
