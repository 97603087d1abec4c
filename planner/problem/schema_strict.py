"""The strict base of every schema class (:mod:`planner.problem.schema`): a frozen pydantic model that
forbids unknown keys and non-finite numbers, and scalar types that never coerce."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Strict

__all__ = ["Bool", "Int", "Num", "Str"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


# Strict scalar types: no silent coercion of booleans or strings into numbers, nor of numbers
# into booleans or integers.
Num = Annotated[float, Strict()]
Int = Annotated[int, Strict()]
Bool = Annotated[bool, Strict()]
Str = Annotated[str, Strict()]
