"""What every spec section shares: the pydantic base that rejects unknown keys and non-finite numbers, and the
field helpers that put each number's SI unit in its description (the JSON Schema, error messages and sweep tables
read it there)."""

from __future__ import annotations

from typing import Any, get_args

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from pnsa_cli.spec.messages import unit_suffix


def quantity(unit: str, description: str, default: Any = ..., **constraints: Any) -> Any:
    """A numeric spec field whose description ends with its SI unit, e.g. ``[N/m]``."""
    return Field(default, description=f"{description} [{unit}]", json_schema_extra={"unit": unit}, **constraints)


def count(description: str, default: Any = ..., **constraints: Any) -> Any:
    """An integer spec field (a number of points, intervals, iterations): dimensionless, unit [1]."""
    return quantity("1", description, default, **constraints)


class Section(BaseModel):
    """Every spec section rejects unknown keys, non-finite numbers, and booleans where a number is due."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, frozen=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, value: Any, info: ValidationInfo) -> Any:
        # YAML reads yes/no/on/off/true as booleans, and pydantic would take them as 1.0 and 0.0.
        if isinstance(value, bool) and info.field_name is not None:
            annotation = cls.model_fields[info.field_name].annotation
            kinds = {a for a in (annotation, *get_args(annotation)) if a in (float, int)}  # float | None counts too
            if kinds:
                want = "an integer" if kinds == {int} else "a number"
                raise ValueError(f"must be {want}{unit_suffix(cls.model_fields[info.field_name])} (got {value!r})")
        return value
