"""Field types shared by the validated models."""

import sys
from typing import Annotated

from pydantic import AfterValidator, Strict


def _normal(value: float) -> float:
    """Subnormal numbers (0 < |x| < 2.2e-308) are refused: no physical input is one,
    and the unit takes only normal values (its block would refuse it after the save)."""
    if value != 0.0 and abs(value) < sys.float_info.min:
        raise ValueError(f"must be 0 or at least {sys.float_info.min:.3g} in magnitude")
    return value


# Values that must arrive as what they are: "66" or true for a number, 1 or "yes"
# for a flag, 1.0 for a count are errors, not silently coerced. A Real accepts an
# integer (JSON has one number type for a person writing 66).
Real = Annotated[float, Strict(), AfterValidator(_normal)]
Whole = Annotated[int, Strict()]
Flag = Annotated[bool, Strict()]
