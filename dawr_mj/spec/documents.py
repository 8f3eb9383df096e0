"""YAML documents read and written safely: size, alias and depth limits, YAML 1.2's core schema,
`--set key.path=value` overrides, and plain Python values for what a document built in Python
holds. Every failure is a `ScenarioError` naming the file.
"""

from __future__ import annotations

import re
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import yaml

from dawr_mj.artifacts import read_regular
from dawr_mj.errors import Problem, ScenarioError, did_you_mean_file

MAX_FILE_BYTES = 1_000_000
MAX_ALIASES = 64
MAX_NODES = 100_000
"""Nodes (scalars, lists, mappings) a YAML document may expand to, each alias counted as a copy of
what it names: a scenario has a few hundred; the bound keeps validation and messages quick."""
MAX_DEPTH = 64
"""Nesting levels a YAML document may have (a scenario needs about 6)."""


class _LimitedLoader(yaml.SafeLoader):
    """SafeLoader that refuses what no scenario needs and what could exhaust the machine: many
    aliases, documents that expand past MAX_NODES nodes (an alias is a full copy of what it names,
    so a few nested ones make an expansion bomb), recursive anchors, deep nesting (PyYAML composes
    recursively), duplicate keys (PyYAML keeps the last silently, so a file would not mean what it
    reads as) and merge keys (`<<`, whose merged keys override silently).

    Plain scalars are read by YAML 1.2's core schema (`_CORE_SCHEMA`), not PyYAML's YAML 1.1: only
    true/false are booleans (`off` is the string 'off'), `1e-3` is a number, `1:30` is a string.
    """

    yaml_implicit_resolvers: dict = {}  # none of PyYAML's YAML 1.1 ones: the core schema's are added below

    def __init__(self, stream: Any):
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0
        self._sizes: dict[yaml.Node, int] = {}
        """Each composed node's expanded size: itself and everything below it, aliases expanded."""

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            alias = self.peek_event()
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _marked(f"more than {MAX_ALIASES} aliases: refused", alias.start_mark)
            target = self.anchors.get(alias.anchor)
            if target is not None and target not in self._sizes:  # still being composed
                raise _marked(f"the alias *{alias.anchor} is inside its own anchor (a recursive "
                              "document): refused", alias.start_mark)
            return super().compose_node(parent, index)  # the target, already counted
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise _marked(f"nesting deeper than {MAX_DEPTH} levels: refused",
                              self.peek_event().start_mark)
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        self._sizes[node] = size = 1 + sum(self._sizes[child] for child in _children(node))
        if size > MAX_NODES:
            raise _marked(f"this value expands to more than {MAX_NODES} nodes, each alias counted as a "
                          "copy of what it names: refused", node.start_mark)
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> dict:
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == _MERGE_TAG:
                raise _marked("merge keys (<<) are not supported: write the keys out", key_node.start_mark)
            key = self.construct_object(key_node, deep=True)
            if isinstance(key, Hashable) and key in seen:
                raise _marked(f"duplicate key {key!r}", key_node.start_mark)
            if isinstance(key, Hashable):
                seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_core_scalar(self, node: Any) -> Any:
        """A bool, int or null scalar (plain, or tagged explicitly) as YAML 1.2's core schema reads it."""
        text = self.construct_scalar(node)
        kind = node.tag.rsplit(":", 1)[-1]
        if not _CORE_SCHEMA[kind].fullmatch(text):
            raise yaml.constructor.ConstructorError(
                None, None, f"{text!r} is not a YAML 1.2 {_CORE_NAMES[kind]}", node.start_mark)
        if kind == "bool":
            return text.lower() == "true"
        if kind == "null":
            return None
        base = {"0o": 8, "0x": 16}.get(text[:2], 10)
        try:
            return int(text[2:] if base != 10 else text, base)
        except ValueError:  # more digits than Python converts (sys.get_int_max_str_digits)
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {len(text)} digits is too long", node.start_mark) from None


_MERGE_TAG = "tag:yaml.org,2002:merge"
_CORE_SCHEMA = {
    "null": re.compile(r"null|Null|NULL|~|"),
    "bool": re.compile(r"true|True|TRUE|false|False|FALSE"),
    "int": re.compile(r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+"),
    "float": re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
                        r"|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)"),
}
"""The plain scalars YAML 1.2's core schema resolves (its section 10.3.2); anything else is a string."""
_CORE_NAMES = {"null": "null", "bool": "boolean (true or false)", "int": "integer"}

_FIRST_CHARACTERS = {"null": [*"~nN", ""], "bool": [*"tTfF"], "int": [*"-+0123456789"],
                     "float": [*"-+.0123456789"]}
"""The characters a plain scalar of each kind may start with ("": the empty scalar), for PyYAML's lookup."""

for _kind, _pattern in _CORE_SCHEMA.items():
    _tag = f"tag:yaml.org,2002:{_kind}"
    _whole = re.compile(f"^(?:{_pattern.pattern})$")
    _LimitedLoader.add_implicit_resolver(_tag, _whole, _FIRST_CHARACTERS[_kind])
    if _kind != "float":  # PyYAML's float constructor reads 1.2's floats as they are
        _LimitedLoader.add_constructor(_tag, _LimitedLoader.construct_core_scalar)
_LimitedLoader.add_implicit_resolver(_MERGE_TAG, re.compile(r"^<<$"), ["<"])  # to refuse it by name


class _CoreDumper(yaml.SafeDumper):
    """SafeDumper that quotes every string `_LimitedLoader` would read as something else (`1e3`,
    `0o17`; PyYAML's own resolvers know only YAML 1.1's), so that what it writes reads back as it was."""

    yaml_implicit_resolvers = _LimitedLoader.yaml_implicit_resolvers


def dump_yaml(value: Any, **options: Any) -> str:
    """`value` as YAML that `read_yaml` and `--set` read back equal (`yaml.dump`'s options)."""
    return yaml.dump(value, Dumper=_CoreDumper, **options)


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [part for pair in node.value for part in pair]
    return node.value if isinstance(node, yaml.SequenceNode) else []


def _marked(problem: str, mark: Any) -> yaml.MarkedYAMLError:
    return yaml.MarkedYAMLError(problem=problem, problem_mark=mark)


def parse_yaml(text: str) -> Any:
    return yaml.load(text, Loader=_LimitedLoader)  # noqa: S506 - a SafeLoader subclass


def read_yaml(path: str | Path, *, what: str = "scenario file") -> Any:
    """Read one YAML document safely; every failure is a `ScenarioError` naming the file.

    `what` names the document in the messages: "no such scenario file (did you mean ...?)".
    """
    path = Path(path)
    name = str(path)

    def refused(value: str, allowed: str) -> ScenarioError:
        return ScenarioError([Problem(name, "", value, allowed)])

    if path.is_dir():
        raise refused(name, f"a folder, not a {what}")
    if not path.exists():
        raise refused(name, f"no such {what}{did_you_mean_file(path)}")
    try:
        data = read_regular(path, limit=MAX_FILE_BYTES + 1)  # a FIFO or a device: refused, never read
        if len(data) > MAX_FILE_BYTES:
            size = path.stat().st_size
            raise refused(f"{size} bytes", f"a scenario file must be under {MAX_FILE_BYTES} bytes")
        text = data.decode("utf-8")
        if "\0" in text:
            raise refused("binary data", "a UTF-8 YAML text file (this one holds NUL bytes)")
        return parse_yaml(text)
    except UnicodeDecodeError as exc:
        raise refused("binary data", f"a UTF-8 YAML file ({exc.reason})") from None
    except OSError as exc:
        raise refused(name, f"not readable ({exc.strerror or exc})") from None
    except yaml.YAMLError as exc:
        raise ScenarioError([_yaml_problem(name, "", exc)]) from None


def _yaml_problem(file: str, field: str, exc: yaml.YAMLError) -> Problem:
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "document"
    reason = getattr(exc, "problem", None) or str(exc)
    if "tag:yaml.org,2002:python/" in reason:
        reason = "Python tags (!!python/...) are refused: a scenario is data, never code"
    return Problem(file, field, where, f"valid YAML ({reason})")


def apply_overrides(doc: Any, overrides: list[str], *, file: str = "") -> Any:
    """Apply `a.b.c=value` overrides (value parsed as YAML) to a plain document, in order."""
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ScenarioError([Problem(file, "--set", item, "use the form key.path=value")])
        try:
            value = parse_yaml(raw)
        except yaml.YAMLError as exc:
            raise ScenarioError([_yaml_problem(file, key, exc)]) from None
        if not isinstance(doc, dict):
            raise ScenarioError([Problem(file, "", type(doc).__name__, "a mapping at the top level")])
        node: Any = doc
        parts = key.split(".")
        for depth, part in enumerate(parts[:-1]):
            node = _child(node, part, file, ".".join(parts[: depth + 1]), create=True)
        last = parts[-1]
        if isinstance(node, list):
            index = _index(node, last, file, key)
            node[index] = value
        elif isinstance(node, dict):
            node[last] = value
        else:
            parent = ".".join(parts[:-1])
            raise ScenarioError([Problem(file, parent, node, f"a mapping or list to set '{last}' in")])
    return doc


def _child(node: Any, part: str, file: str, path: str, *, create: bool) -> Any:
    if isinstance(node, list):
        return node[_index(node, part, file, path)]
    if isinstance(node, dict):
        if part not in node or node[part] is None:
            if not create:
                raise KeyError(part)
            node[part] = {}
        return node[part]
    raise ScenarioError([Problem(file, path, node, "a mapping or list to descend into")])


def _index(node: list, part: str, file: str, path: str) -> int:
    """`part` as a position in `node`: ASCII digits only (int() would also take -1, +1, 1_0, ' 1')."""
    if re.fullmatch(r"[0-9]+", part) and int(part) < len(node):
        return int(part)
    allowed = f"an index from 0 to {len(node) - 1}" if node else "no index: the list is empty"
    raise ScenarioError([Problem(file, path, part, allowed)])


def python_values(value: Any, depth: int = 0) -> Any:
    """`value` with numpy scalars and arrays as the Python numbers, booleans and lists they hold,
    and tuples as lists: what a document built in Python may hold where YAML gives an int, a
    float, a bool or a list. The types stay what they are (an `np.bool_` is a boolean, refused
    where a number is asked); past MAX_DEPTH levels values are left for validation to refuse."""
    if depth > MAX_DEPTH:
        return value
    if isinstance(value, dict):
        return {key: python_values(item, depth + 1) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [python_values(item, depth + 1) for item in value]
    if type(value).__module__ == "numpy" and hasattr(value, "tolist"):  # np.float64(1), np.array([1, 2])
        return python_values(value.tolist(), depth + 1)
    return value
