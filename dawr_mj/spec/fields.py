"""The value types and the strict base model every part of the scenario schema is built from."""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
PerJoint = Finite | list[Finite]
PerJointPositive = Positive | list[Positive]
PerJointNonNegative = NonNegative | list[NonNegative]
Vector3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]


class Strict(BaseModel):
    """Unknown keys are refused, and every value must have its field's type: numbers are numbers
    (an integer where a float is asked is one), booleans are booleans, strings are strings;
    nothing is converted (pydantic's lax mode reads `true` as 1 and "100" as 100). The unit a
    field's docstring declares (`[N or N m]`) is read into messages (`dawr_mj.spec.messages`)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


def is_folder_name(name: str) -> bool:
    """Whether `name` is one plain folder name: letters, digits, _, - and ., not starting with a
    dot (so not `.`, `..` or hidden), no separators."""
    return _FOLDER_NAME.fullmatch(name) is not None


def _folder_name(name: str) -> str:
    if not is_folder_name(name):
        raise ValueError("letters, digits, _, - and . (not first): the name of the run's folder, so never "
                         "'.', '..', a hidden name or a path")
    return name


_FOLDER_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9_.-]*")
RunName = Annotated[str, AfterValidator(_folder_name)]
"""A scenario's or sweep's name: the default output folder is runs/NAME, so it must stay one
folder inside runs/ (no separators, not `.` or `..`, not hidden)."""

SampleCount = Annotated[int, Field(ge=0, le=10_000, strict=True)]
"""A whole number of control samples."""
