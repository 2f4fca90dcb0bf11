"""The array type of the model's vectorised paths, for annotations: float64 elements.

A bare `np.ndarray` is an array of anything, whose arithmetic numpy's stubs type as Any;
this one's arithmetic stays an array of floats.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IndexArray = npt.NDArray[np.intp]

# A float (one flight) or a FloatArray (a batch of flights), in the formulas written once
# for both (sim._equations.path_rates, sim.discrete): numpy's stubs cannot type arithmetic
# that mixes the two, so such a value is Any, by this name.
FloatOrArray = Any
