"""The wheel carries the manual built: `mkdocs build` of docs/ into the build's copy of
app/guide/, beside the dashboard (pyproject.toml holds everything else). A clone builds
it with `make guide` instead."""

import os
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


# (the command app.manual.build_site runs too: the build environment has MkDocs, not
# the project's own dependencies, so it cannot import it)
class BuildWithGuide(build_py):
    def run(self) -> None:
        super().run()
        if self.editable_mode:  # (an editable install serves the clone's app/guide/)
            return
        site = (Path(self.build_lib) / "app" / "guide").resolve()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "mkdocs",
                "build",
                "--strict",
                "--quiet",
                "--config-file",
                str(HERE / "mkdocs.yml"),
                "--site-dir",
                str(site),
            ],
            check=True,
            env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
        )


setup(cmdclass={"build_py": BuildWithGuide})
