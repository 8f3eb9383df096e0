"""Generated parts of a Markdown file: the text between a begin and an end marker line.

A generated part sits between two HTML comment lines, each alone on its line, once each and in
order; everything outside them belongs to the file's authors and is kept byte for byte. Two
kinds of markers use this:

    <!-- suite:begin --> ... <!-- suite:end -->                the suite's tables (`suite_publish`)
    <!-- numbers:NAME:begin --> ... <!-- numbers:NAME:end -->  a block of numbers (`numbers`)

`span` finds one named pair; `named_spans` finds every `PREFIX:NAME` pair of a file. Both refuse
a marker that is missing, repeated or out of order with a `ScenarioError` naming the file, the
marker and what was found, so a caller can refuse before any work is done and nothing is
half-written.
"""

from __future__ import annotations

import re
from pathlib import Path

from dawr_mj.errors import Problem, ScenarioError


def _offsets(lines: list[str]) -> list[int]:
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    return offsets


def span(path: Path, text: str, begin: str, end: str, *, field: str, allowed: str) -> tuple[int, int]:
    """(the index just after the `begin` line, the index of the `end` line's start) in `text`.

    A `ScenarioError` naming `path` and `field` (the option or marker reported) when `begin` and
    `end` are not each alone on a line exactly once, `begin` first; `allowed` says what the
    file should hold.
    """
    lines = text.splitlines(keepends=True)
    begins = [k for k, line in enumerate(lines) if line.strip() == begin]
    ends = [k for k, line in enumerate(lines) if line.strip() == end]
    if len(begins) != 1 or len(ends) != 1 or begins[0] > ends[0]:
        found = ("the end first: " if len(begins) == len(ends) == 1 else "") + (
            f"{len(begins)} '{begin}' and {len(ends)} '{end}'")
        raise ScenarioError([Problem(str(path), field, found, allowed)])
    offsets = _offsets(lines)
    return offsets[begins[0] + 1], offsets[ends[0]]


def named_spans(path: Path, text: str, prefix: str) -> dict[str, tuple[int, int]]:
    """{NAME: span} for every `<!-- PREFIX:NAME:begin -->` ... `<!-- PREFIX:NAME:end -->` pair
    of `text`, in the file's order (`span` for each). A marker of the prefix that is not part of
    one well-formed pair, or pairs that nest or overlap, are one `ScenarioError` naming the file
    and each bad marker."""
    pattern = re.compile(rf"^<!-- {re.escape(prefix)}:([A-Za-z0-9_]+):(begin|end) -->$")
    loose = re.compile(rf"^\s*<!--\s*{re.escape(prefix)}:")
    lines = text.splitlines(keepends=True)
    problems, seen = [], {}
    for number, line in enumerate(lines, 1):
        match = pattern.match(line.strip())
        if match:
            seen.setdefault(match[1], []).append(number)
        elif loose.match(line):
            problems.append(Problem(str(path), f"line {number}", line.strip(),
                                    f"'<!-- {prefix}:NAME:begin -->' or '<!-- {prefix}:NAME:end -->' "
                                    "alone on its line (NAME: letters, digits, _)"))
    spans = {}
    for name in seen:
        begin, end = f"<!-- {prefix}:{name}:begin -->", f"<!-- {prefix}:{name}:end -->"
        try:
            spans[name] = span(path, text, begin, end, field=f"{prefix}:{name}",
                               allowed=f"one '{begin}' line and, after it, one '{end}' line")
        except ScenarioError as error:
            problems += error.problems
    ordered = sorted(spans.items(), key=lambda item: item[1])
    for (first, (_, first_end)), (second, (second_start, _)) in zip(ordered, ordered[1:], strict=False):
        if second_start <= first_end:  # a begin line at or before the previous end line
            problems.append(Problem(str(path), f"{prefix}:{second}", "inside the block "
                                    f"'{prefix}:{first}'", "blocks one after the other, never nested"))
    if problems:
        raise ScenarioError(problems)
    return dict(ordered)


def replaced(text: str, spans: dict[str, tuple[int, int]], blocks: dict[str, str]) -> str:
    """`text` with the part of each `spans[NAME]` replaced by `blocks[NAME]` (names not in
    `blocks` keep their part); `spans` as `named_spans` gives them."""
    out, at = [], 0
    for name, (start, end) in sorted(spans.items(), key=lambda item: item[1]):
        if name in blocks:
            out += [text[at:start], blocks[name]]
            at = end
    return "".join(out) + text[at:]
