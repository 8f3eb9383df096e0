"""pydantic's validation errors as the project's `Problem`s: one per field, with the dotted path
as the document spells it, what the field takes, and a suggestion for a typo."""

from __future__ import annotations

import ast
import inspect
import re
import textwrap
from typing import Any, NamedTuple, get_args, get_origin

from pydantic import BaseModel, ValidationError

from dawr_mj.compensators.registry import known_names
from dawr_mj.errors import Problem, _show, did_you_mean
from dawr_mj.spec.laws import PLUGIN, SPEC_MODELS, PluginSpec
from dawr_mj.spec.schema import Scenario
from dawr_mj.spec.signals import KIND_MODELS

TAGGED_MODELS = {**KIND_MODELS, **SPEC_MODELS, PLUGIN: PluginSpec}
"""Every tag a discriminated union may put in an error location, and the model it names."""


def problems_from_validation(exc: ValidationError, file: str, root: type[BaseModel]) -> list[Problem]:
    """Turn pydantic's errors into our Problems, one per error, with a suggestion for typos."""
    return [problem for problem, _ in classified_problems(exc, file, root)]


def classified_problems(exc: ValidationError, file: str, root: type[BaseModel]) -> list[tuple[Problem, str]]:
    """`problems_from_validation`'s Problems, each with pydantic's error type (`float_type`,
    `greater_than`, ...): `is_wrong_type` tells a value of the wrong type from a wrong value."""
    problems = []
    for err in exc.errors(include_url=False):
        raw = [str(p) for p in err["loc"] if str(p) != "[key]"]  # a bad mapping key: the key is the path
        kind = err["type"]
        # pydantic reports unions as one error per member: `_walk` drops the member tags; an
        # unknown key is the last part whatever it is named (a key may be called `str` too)
        last = raw[-1:] if kind == "extra_forbidden" else []
        parents = [p for p in raw[: len(raw) - len(last)] if not _is_type_tag(p)]
        place = _walk(root, parents)
        loc = place.path + last
        field = ".".join(loc)
        value = err.get("input")
        if kind == "extra_forbidden":
            allowed = _allowed_keys(root, parents)
            message = f"unknown field{did_you_mean(loc[-1], allowed)}; allowed: {', '.join(sorted(allowed))}"
        elif kind == "missing":
            value = "nothing"
            message = "this field is required"
        elif kind in ("union_tag_invalid", "union_tag_not_found"):
            ctx = err.get("ctx", {})
            value = ctx.get("tag", value)
            if loc and loc[0] == "compensators":
                names = known_names()
                hint = did_you_mean(value, names)
                message = (f"a compensator name, one of: {', '.join(names)}{hint}, or a mapping "
                           "{name: NAME, class: MODULE:ATTRIBUTE} for a law of your own")
            else:
                message = f"unknown kind; allowed: {ctx.get('expected_tags', '').replace(chr(39), '')}"
                field = f"{field}.kind"
        elif kind == "literal_error":  # pydantic's "input should be 'a', 'b' or 'c'"
            expected = re.findall(r"'([^']*)'", err.get("ctx", {}).get("expected", ""))
            message = _message(err) + did_you_mean(value, expected)
        else:
            message = _message(err, place)
        problems.append((Problem(file, field, value, message), kind))
    return _dedupe(problems)


def is_wrong_type(kind: str) -> bool:
    """Whether pydantic's error type `kind` says the value is not of the field's type."""
    return kind in _EXPECTED_TYPES


def wrong_type_problems(doc: dict, *, file: str, under: str) -> list[Problem]:
    """The problems of `doc` as a scenario that are values of the wrong type at the dotted field
    `under` or inside it (a `true` for a number); wrong values of the right type are not among them."""
    try:
        Scenario.model_validate({**doc, "source": file})
    except ValidationError as exc:
        return [p for p, kind in classified_problems(exc, file, Scenario)
                if is_wrong_type(kind) and (p.field == under or p.field.startswith(under + "."))]
    return []


def _is_type_tag(part: str) -> bool:
    """pydantic's names for the members of a plain union (`float`, `list[float]`, ...)."""
    return part in {"float", "list[float]", "str", "int", "bool"} or part.startswith(
        ("list[", "function-", "constrained-", "tagged-union")
    )


def _message(err: dict, place: _Place | None = None) -> str:
    if err["type"] in _EXPECTED_TYPES:
        return _type_message(err["type"], err.get("input"), place)
    msg = err["msg"]
    msg = msg.replace("Value error, ", "")
    replacements = {
        "finite_number": "must be a finite number (not NaN or infinity)",
    }
    return replacements.get(err["type"], msg[:1].lower() + msg[1:])


_EXPECTED_TYPES = {
    "float_type": "a number",
    "int_type": "an integer",
    "bool_type": "a boolean: true or false",
    "string_type": "a string",
    "list_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
}
"""What a field of each kind takes, by pydantic's strict-mode error type."""


_YAML_11_BOOLEANS = ("yes", "no", "on", "off", "y", "n")
"""Words YAML 1.1 (PyYAML's SafeLoader) reads as booleans, strings to the loader."""


_NUMBER_WITH_UNIT = re.compile(
    r"\s*(?P<number>[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*[A-Za-z%\u00b0\u00b5].*"
)
"""A number followed by a unit (`200 Nm`, `"0.5 s"`, `90deg`): YAML reads it as a string."""
_DECLARED_UNIT = re.compile(r"\[(?=[^\]]*[A-Za-z])([A-Za-z0-9][A-Za-z0-9 /^*.,]*)\]")
"""A unit as a field's docstring declares it: `[N or N m]`, `[1/s^2]`, `[m, rad or N]` (not a
range such as `[0, 1]`)."""


def _type_message(kind: str, value: Any, place: _Place | None = None) -> str:
    """What the field takes, and why the value is not that when YAML makes it look alike; the
    field's docstring (at `place` in the schema, if known) gives the unit of a number written
    with one."""
    expected = _EXPECTED_TYPES[kind]
    if kind in ("float_type", "int_type"):
        if isinstance(value, bool):
            return f"{expected} (a boolean is not a number)"
        if isinstance(value, str) and (written := _NUMBER_WITH_UNIT.fullmatch(value)) is not None:
            declared = _DECLARED_UNIT.search(field_docstring(place.owner, place.name) if place else "")
            unit = f" in {declared.group(1)} (the field's unit)" if declared else ""
            return f"{expected}{unit}, written without its unit: {written.group('number')}"
        if isinstance(value, str):
            return f"{expected} (a string is not a number: write it without quotes)"
        if kind == "int_type" and isinstance(value, float) and value.is_integer():
            return f"{expected} (written without a decimal point)"
    if kind == "string_type" and isinstance(value, (bool, int, float)):
        read_as = "a boolean" if isinstance(value, bool) else "a number"
        return f"{expected} (unquoted, {_show(value)} is {read_as}: put it in quotes)"
    if kind == "bool_type" and isinstance(value, str) and value.lower() in _YAML_11_BOOLEANS:
        return f"{expected} (as in YAML 1.2, {value} is a string)"
    return expected


def _dedupe(problems: list[tuple[Problem, str]]) -> list[tuple[Problem, str]]:
    """One Problem per field. Several union members fail for one field: keep the first
    explanation; and where one member refused the value's type (`mismatched`: a list is not a
    number) while another looked inside it, keep only the inner, more precise, problems."""
    seen: dict[str, tuple[Problem, str]] = {}
    for problem, kind in problems:
        seen.setdefault(problem.field, (problem, kind))
    mismatched = {p.field for p, kind in problems if kind.endswith(("_type", "_parsing"))}
    inner = {f for f in seen for g in seen if g.startswith(f + ".")} if len(seen) > 1 else set()
    return [pair for f, pair in seen.items() if not (f in inner and f in mismatched)]


def _allowed_keys(root: type[BaseModel], loc: list[str]) -> list[str]:
    model = _walk(root, loc).model
    keys = list(model.model_fields) if model is not None else []
    return [k for k in keys if k != "source"]


class _Place(NamedTuple):
    """Where an error location leads in the schema."""

    path: list[str]
    """The location without union-member tags."""
    model: Any
    """The model it ends in, or None."""
    owner: Any
    """The model that has the last field it names (a list index or mapping key inside it
    aside), or None."""
    name: str
    """That field's name."""


def _walk(root: type[BaseModel], loc: list[str]) -> _Place:
    """Follow an error location through the schema. Mapping keys (e.g. `expect.daw`) and list
    indices are skipped."""
    models: list[Any] = [root]
    keys = 0
    clean = []
    owner, name = None, ""
    for part in loc:
        if keys:
            keys -= 1
        elif part.isdigit():
            pass
        elif part in TAGGED_MODELS and TAGGED_MODELS[part] in models:
            # a discriminated union names the member its tag chose; the member is the model
            models = [TAGGED_MODELS[part]]
            continue
        else:
            owner, name = next((m for m in models if part in m.model_fields), None), part
            models, keys = ([], 0) if owner is None else field_models(owner.model_fields[part].annotation)
        clean.append(part)
    return _Place(clean, models[0] if len(models) == 1 else None, owner, name)


def field_docstring(model: Any, name: str) -> str:
    """The docstring written under field `name`'s annotation in the body of `model` or of the
    base that declares it ("" if none, or if the class has no source). Read from the source only
    when a message asks for it: pydantic's `use_attribute_docstrings` reads every model's source
    at import, about 0.15 s of every command."""
    for cls in getattr(model, "__mro__", ()):
        if name not in vars(cls).get("__annotations__", {}):
            continue
        try:
            body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
        except (OSError, TypeError, SyntaxError, IndexError, AttributeError):
            return ""
        for statement, after in zip(body, body[1:], strict=False):  # each statement and the next
            if (isinstance(statement, ast.AnnAssign) and isinstance(statement.target, ast.Name)
                    and statement.target.id == name and isinstance(after, ast.Expr)
                    and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str)):
                return after.value.value
        return ""
    return ""


def field_models(annotation: Any) -> tuple[list[Any], int]:
    """The models a field's value may be, and how many mapping levels lie in between."""
    depth = 0
    while get_origin(annotation) is dict:
        annotation = get_args(annotation)[1]
        depth += 1
    return _models_in(annotation), depth


def _models_in(annotation: Any) -> list[Any]:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in getattr(annotation, "__args__", ()) or () for m in _models_in(arg)]
