"""The optional parts of the package: a command that needs one that is not installed
says in one line which extra brings it."""

from __future__ import annotations

import importlib
from types import ModuleType

from ..errors import InputError

# module -> (the extra that brings it, what needs it)
EXTRAS = {
    "matplotlib": ("plot", "--plot"),
    "distributed": ("dask", "--scheduler"),
}


def need(module: str) -> ModuleType:
    """`module`, imported; an InputError naming the extra when it is not installed."""
    extra, option = EXTRAS[module]
    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(
            f"{option} needs {module}, which is not installed: pip install 'ocs-bench[{extra}]'"
        ) from None
