"""Generated parts of a Markdown file: the text between a begin and an end marker line.

A generated part sits between two HTML comment lines, each alone on its line, once each and in
order; everything outside them belongs to the file's authors and is kept byte for byte. Two
kinds of markers use this:

    <!-- suite:begin --> ... <!-- suite:end -->                the suite's tables (`suite_publish`)
    <!-- numbers:NAME:begin --> ... <!-- numbers:NAME:end -->  a block of numbers (`numbers`)

`span` finds one named pair; `named_spans` finds every `PREFIX:NAME` pair of a file. Both refuse
a marker that is missing, repeated or out of order with a `ScenarioError` naming the file, the
marker and what was found, so a caller can refuse before any work is done and nothing is
half-written. A marker line inside a fenced code block (``` or ~~~) is an example of one, as a
README documenting the markers shows them: it does not count.

The file is read and written as stored (`read_markdown`, `write_markdown`): a file with CRLF line
endings keeps them, and a generated part is written in the line ending of its begin marker's
line (`replaced`, `as_written`). A symbolic link to the file stays a link: its target is
rewritten, in its own folder.
"""

from __future__ import annotations

import re
from pathlib import Path

from dawr_mj.artifacts import read_regular, write_atomic
from dawr_mj.errors import Problem, ScenarioError


def read_markdown(path: Path) -> str:
    """The file's text exactly as stored, its line endings kept (no newline translation); a
    folder, FIFO, socket or device is a `NotRegularFile`, other failures `OSError` or
    `UnicodeDecodeError` for the caller to word."""
    return read_regular(Path(path)).decode("utf-8")


def write_markdown(path: Path, text: str) -> None:
    """Replace the file with `text` atomically; through a link to it, the link's target."""
    write_atomic(Path(path), text.encode("utf-8"), through_link=True)


def _lines(text: str) -> list[str]:
    """`text` cut after each LF, the line ending kept with its line (a CRLF's CR stays on it)."""
    lines = [line + "\n" for line in text.split("\n")]
    lines[-1] = lines[-1][:-1]
    return lines if lines[-1] else lines[:-1]


_FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})(.*)$")


def _fenced(lines: list[str]) -> set[int]:
    """The indices of the lines of fenced code blocks, their fence lines included (CommonMark: a
    fence of 3 or more backticks or tildes, indented at most 3 spaces, closed by a fence of the
    same character at least as long with nothing after it, or by the end of the file)."""
    inside: set[int] = set()
    fence = None
    for k, line in enumerate(lines):
        match = _FENCE.match(line.rstrip("\r\n"))
        if fence is None:
            if match and not (match[1][0] == "`" and "`" in match[2]):  # `` ```a` `` is inline code
                fence = match[1]
                inside.add(k)
            continue
        inside.add(k)
        if match and match[1][0] == fence[0] and len(match[1]) >= len(fence) and not match[2].strip():
            fence = None
    return inside


def _offsets(lines: list[str]) -> list[int]:
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    return offsets


def span(path: Path, text: str, begin: str, end: str, *, field: str, allowed: str) -> tuple[int, int]:
    """(the index just after the `begin` line, the index of the `end` line's start) in `text`.

    A `ScenarioError` naming `path` and `field` (the option or marker reported) when `begin` and
    `end` are not each alone on a line exactly once (outside fenced code blocks), `begin` first;
    `allowed` says what the file should hold.
    """
    lines = _lines(text)
    fenced = _fenced(lines)
    begins = [k for k, line in enumerate(lines) if line.strip() == begin]
    ends = [k for k, line in enumerate(lines) if line.strip() == end]
    examples = sum(k in fenced for k in begins + ends)
    begins, ends = [k for k in begins if k not in fenced], [k for k in ends if k not in fenced]
    if len(begins) != 1 or len(ends) != 1 or begins[0] > ends[0]:
        found = ("the end first: " if len(begins) == len(ends) == 1 else "") + (
            f"{len(begins)} '{begin}' and {len(ends)} '{end}'")
        if examples:  # said in `allowed`: the value is cut short in a message
            allowed += f" ({examples} marker lines in fenced code blocks do not count)"
        raise ScenarioError([Problem(str(path), field, found, allowed)])
    offsets = _offsets(lines)
    return offsets[begins[0] + 1], offsets[ends[0]]


def named_spans(path: Path, text: str, prefix: str) -> dict[str, tuple[int, int]]:
    """{NAME: span} for every `<!-- PREFIX:NAME:begin -->` ... `<!-- PREFIX:NAME:end -->` pair
    of `text`, in the file's order (`span` for each). A marker of the prefix that is not part of
    one well-formed pair, or pairs that nest or overlap, are one `ScenarioError` naming the file
    and each bad marker. Lines in fenced code blocks are not markers."""
    pattern = re.compile(rf"^<!-- {re.escape(prefix)}:([A-Za-z0-9_]+):(begin|end) -->$")
    loose = re.compile(rf"^\s*<!--\s*{re.escape(prefix)}:")
    lines = _lines(text)
    fenced = _fenced(lines)
    problems, seen = [], {}
    for number, line in enumerate(lines, 1):
        if number - 1 in fenced:
            continue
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


def as_written(text: str, start: int, block: str) -> str:
    """`block` (LF line endings) as it is written into `text` at `start`, a span's start: in the
    line ending of the begin marker's line, CRLF or LF."""
    newline = "\r\n" if text.endswith("\r\n", 0, start) else "\n"
    return block.replace("\r\n", "\n").replace("\n", newline)


def replaced(text: str, spans: dict[str, tuple[int, int]], blocks: dict[str, str]) -> str:
    """`text` with the part of each `spans[NAME]` replaced by `blocks[NAME]` (`as_written`: in the
    file's line ending; names not in `blocks` keep their part); `spans` as `named_spans` or `span`
    gives them. Every byte outside the replaced parts is kept."""
    out, at = [], 0
    for name, (start, end) in sorted(spans.items(), key=lambda item: item[1]):
        if name in blocks:
            out += [text[at:start], as_written(text, start, blocks[name])]
            at = end
    return "".join(out) + text[at:]
