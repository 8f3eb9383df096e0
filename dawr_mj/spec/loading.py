"""A scenario from a file or a plain document: read, overridden, validated, its rules checked.

Every problem becomes a `Problem` naming the file, the dotted field path, the value and what is
allowed; all problems of a document are reported together in one `ScenarioError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ValidationError

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.spec.documents import apply_overrides, python_values, read_yaml
from dawr_mj.spec.messages import problems_from_validation
from dawr_mj.spec.rules import consistency_problems, expectation_problems
from dawr_mj.spec.schema import Scenario

M = TypeVar("M", bound=BaseModel)


def validate_document(model: type[M], doc: Any, *, file: str, what: str, tidy=None) -> M:
    """Validate a plain document into `model` (which has a `source` field the loader fills in).

    `tidy` may rewrite each Problem (e.g. to name a field the way its document spells it).
    """
    if not isinstance(doc, dict):
        raise ScenarioError([Problem(file, "", type(doc).__name__, f"a mapping of {what} fields")])
    if "source" in doc:
        raise ScenarioError([Problem(file, "source", doc["source"], "no such field; the loader sets it")])
    doc = python_values(doc)
    try:
        return model.model_validate({**doc, "source": file})
    except ValidationError as exc:
        problems = problems_from_validation(exc, file, model)
        raise ScenarioError([tidy(p) for p in problems] if tidy else problems) from None


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file.

    overrides: `key.path=value` lines as `dawr-mj run --set` takes them (value parsed as YAML,
    e.g. `"duration=5.0"`, `"disturbances.0.value=80"`), applied in order before validation.
    Raises `ScenarioError` listing every problem (file, field path, value, what is allowed).
    """
    doc = read_yaml(path)
    return validate_scenario(doc, file=str(path), overrides=overrides)


def validate_scenario(doc: Any, *, file: str = "", overrides: list[str] | None = None) -> Scenario:
    """Validate a plain document (after applying `overrides`) into a `Scenario`.

    doc: the scenario as nested dicts and lists, as the YAML file would hold it; `file` is the
    name problems are reported under and the folder a relative `robot.urdf` is read from.
    overrides: as `load_scenario`'s. Raises `ScenarioError` with one `Problem` per invalid field.
    """
    if overrides:
        doc = apply_overrides(doc, list(overrides), file=file)
    scenario = validate_document(Scenario, doc, file=file, what="scenario")
    problems = consistency_problems(scenario) + expectation_problems(scenario)
    if problems:
        raise ScenarioError(problems)
    return scenario
