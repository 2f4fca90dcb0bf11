"""Field types shared by the validated models."""

from typing import Annotated

from pydantic import Strict

# Values that must arrive as what they are: "66" or true for a number, 1 or "yes"
# for a flag, 1.0 for a count are errors, not silently coerced. A Real accepts an
# integer (JSON has one number type for a person writing 66).
Real = Annotated[float, Strict()]
Whole = Annotated[int, Strict()]
Flag = Annotated[bool, Strict()]
