"""Field types shared by the validated models."""

from typing import Annotated

from pydantic import Strict

# A number that must arrive as a number: "66" or true in a vehicle file is an error,
# not silently coerced. Integers are accepted.
Real = Annotated[float, Strict()]
