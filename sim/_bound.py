"""The bound type: an interval of allowed values, its unit and the reason for it
(`sim.bounds` holds the table of them, and re-exports it)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import UnionType
from typing import Any, Union, get_args, get_origin

from annotated_types import Ge, Gt, Le, Lt
from pydantic import BaseModel, Field, ValidationError, ValidatorFunctionWrapHandler, WrapValidator
from pydantic_core import PydanticCustomError, PydanticUndefined


@dataclass(frozen=True)
class Bound:
    """An interval of allowed values, its unit and the reason for it: the one bound type
    of every model's field, every command-line option and every unit parameter."""

    low: float
    high: float
    unit: str = ""
    why: str = ""
    low_open: bool = False  # the low end itself is not allowed
    high_open: bool = False
    integer: bool = False  # whole numbers only (a count, a code)

    @classmethod
    def of_field(cls, model: type[BaseModel], name: str, unit: str = "") -> Bound:
        """The bound of a pydantic field: the Bound that made it (Bound.field), else one
        from its constraints (`gt`/`ge`, `lt`/`le`; ±inf where it has none; whole
        numbers if its annotation is `int`). `unit`: the unit it is stated in. A field
        with no limit at all is a ValueError: an option typed from it would bound
        nothing."""
        info = model.model_fields[name]
        metadata = [*info.metadata, *_optional_metadata(info.annotation)]
        for c in metadata:  # a field made by Bound.field: that Bound itself
            own = getattr(c.func, "__self__", None) if isinstance(c, WrapValidator) else None
            if isinstance(own, cls):
                return replace(own, unit=unit) if unit else own
        lo, hi, lo_open, hi_open = -math.inf, math.inf, False, False
        for c in metadata:
            if isinstance(c, Gt):
                lo, lo_open = float(c.gt), True  # type: ignore[arg-type]
            elif isinstance(c, Ge):
                lo, lo_open = float(c.ge), False  # type: ignore[arg-type]
            elif isinstance(c, Lt):
                hi, hi_open = float(c.lt), True  # type: ignore[arg-type]
            elif isinstance(c, Le):
                hi, hi_open = float(c.le), False  # type: ignore[arg-type]
        if math.isinf(lo) and math.isinf(hi):
            raise ValueError(f"{model.__name__}.{name}: a field without bounds")
        integer = info.annotation is int
        return cls(lo, hi, unit, info.description or "", lo_open, hi_open, integer)

    def field(self, default: Any = PydanticUndefined, **kwargs: Any) -> Any:
        """A pydantic Field with these limits (`gt`/`ge`, `lt`/`le`: the JSON schema's),
        a value outside refused in the bound's words, as the command line and the unit
        say it ('must be in [1, 85] deg')."""
        limits: dict[str, Any] = {}
        if math.isfinite(self.low):
            limits["gt" if self.low_open else "ge"] = self.low
        if math.isfinite(self.high):
            limits["lt" if self.high_open else "le"] = self.high
        info = Field(default, **limits, **kwargs)
        info.metadata.append(WrapValidator(self._in_words))
        return info

    def _in_words(self, value: Any, handler: ValidatorFunctionWrapHandler) -> Any:
        try:
            return handler(value)
        except ValidationError as exc:
            if any(e["type"] in _LIMIT_ERRORS for e in exc.errors()):
                raise PydanticCustomError("bound", self.requirement()) from None
            raise

    def scaled(self, scale: float, unit: str) -> Bound:
        """The same interval in another unit (rad as deg: scale 180/pi)."""
        return replace(self, low=self.low * scale, high=self.high * scale, unit=unit)

    def accepts(self, value: float) -> bool:
        if not math.isfinite(value) or (self.integer and value != math.floor(value)):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def allowed(self, scale: float = 1.0, unit: str | None = None) -> str:
        """'[1, 85] deg': the interval as the error messages and the manual write it."""
        lo, hi = "(" if self.low_open else "[", ")" if self.high_open else "]"
        unit = self.unit if unit is None else unit
        shown = _whole if self.integer else _num
        low, high = shown(self.low * scale), shown(self.high * scale)
        if math.isinf(self.high):  # (a count, a seed: no largest)
            text = f"{'above' if self.low_open else 'at least'} {low}"
        elif math.isinf(self.low):
            text = f"{'below' if self.high_open else 'at most'} {high}"
        else:
            text = f"{lo}{low}, {high}{hi}"
        return f"{text} {unit}" if unit else text

    def refusal(self, given: str) -> str:
        """What is said of a value outside: 'must be in [1, 85] deg (got 95)', as a
        model's field says it (app.errors adds the '(got …)' there)."""
        return f"{self.requirement()} (got {given})"

    def requirement(self) -> str:
        """'must be in [1, 85] deg', 'must be at least 0'."""
        allowed = self.allowed()
        return f"must be {allowed}" if allowed[0] not in "[(" else f"must be in {allowed}"


# pydantic's errors of a limit (gt, ge, lt, le): said in the bound's words instead.
_LIMIT_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}


def _num(value: float) -> str:
    if abs(value) >= 10_000 and value == int(value):
        return f"{int(value):,}".replace(",", " ")  # 100 000, 1 000 000
    return limit_text(value)


def _optional_metadata(annotation: Any) -> list[Any]:
    """The constraints of `X | None`'s X (an Annotated type: its FieldInfo's metadata)."""
    out: list[Any] = []
    for member in get_args(annotation) if get_origin(annotation) in (Union, UnionType) else ():
        for extra in getattr(member, "__metadata__", ()):
            out += getattr(extra, "metadata", [extra])
    return out


def _whole(value: float) -> str:  # a whole limit as written (65535, not 65 535 or 6.5535e+04)
    return f"{int(value)}" if math.isfinite(value) else limit_text(value)


def limit_text(value: float) -> str:
    """A limit as printed: six figures when they are the limit itself, else every
    figure it has (85 deg is 1.4835298641951802 rad: a value typed from a rounded
    1.48353 would be refused at a limit printed as 1.48353)."""
    short = f"{value:.6g}"
    return short if float(short) == value else repr(float(value))
