"""The numbers README and docs quote from runs, regenerated between markers by one command.

`dawr-mj numbers README.md docs/X.md` rewrites, in each file, the part between every
`<!-- numbers:NAME:begin -->` and `<!-- numbers:NAME:end -->` line (`dawr_mj.io.markers`) with
block NAME of `BLOCKS`; everything outside the markers stays byte for byte, and the blocks
are written in the file's line ending (CRLF or LF; markers in fenced code blocks are examples,
not markers; a link to the file stays a link). `--check` writes nothing and exits 1 naming
each block whose text differs from what the code gives now, with a diff. Bench numbers (times,
ratios) are not here: they are measured, and README dates them.

Two kinds of block:

- **run blocks** (`cheap`): tables from single runs of the shipped scenarios
  (`dawr_mj.runners.numbers.runs`), seconds each, and the table of the built-in laws from their
  declarations (`dawr_mj.runners.numbers.laws`), the metrics' definitions and the headline table
  (`dawr_mj.runners.numbers.metrics`); always regenerated, and checked by a test.
- **study blocks**: findings of sweeps of hundreds to 10,000 points (`dawr_mj.runners.numbers.studies`),
  regenerated only with `--with-studies`, which runs (or resumes) each sweep into
  `RUNS/NAME/` and reads its `results.parquet`. Each study block opens with a stamp: the
  SHA-256 of the content of every file it was made from (the sweep specs and their base
  scenarios; a comment does not count) and the MuJoCo version it ran under. Without
  `--with-studies` a study block is checked by its stamp alone: a changed spec or scenario, or
  a MuJoCo other than the locked one (`uv.lock`), makes it stale until it is regenerated.

Bad input (a missing file, a FIFO or a folder in its place, a marker that is unpaired, repeated
or names no block, a file whose folder is not writable) is refused with one `ScenarioError` for
all files before anything runs; every file is written atomically, all of them only after every
block has been made.
"""

from __future__ import annotations

import difflib
import hashlib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.io.locked_versions import LOCKED_FILE, locked_here

PREFIX = "numbers"
ROOT = Path(__file__).resolve().parents[3]
"""The checkout's root: `scenarios/` (a wheel install has none)."""
SCENARIOS = ROOT / "scenarios"
SWEEPS = SCENARIOS / "sweeps"
LOCK = LOCKED_FILE
COMMAND = "dawr-mj numbers"
NOTE = f"<!-- written by `{COMMAND}`: change the code or the scenario, then run it; not this part -->"
STAMP = re.compile(r"^<!-- made by `dawr-mj numbers --with-studies`.*-->(?=\r?$)", re.MULTILINE)


@dataclass(frozen=True)
class Block:
    """One generated block: its marker NAME, how it is made and from what.

    make: `make(context)` -> the block's Markdown (without the note and stamp lines).
    cheap: a run block (seconds; regenerated every time) or a study block (`--with-studies`).
    inputs: the files a study block is made from, relative to the checkout (stamped).
    """

    name: str
    make: Callable[[Context], str]
    cheap: bool = True
    inputs: tuple[str, ...] = ()


@dataclass
class Context:
    """What blocks are made from: runs of shipped scenarios (cached) and sweep tables.

    outcome: `outcome(name, compensators)` -> the ScenarioOutcome of `scenarios/NAME.yaml`
        (compensators None: its own list); tests pass their session cache.
    runs: the folder sweeps run into (`RUNS/NAME`), resumed where they stopped.
    workers: the sweeps' worker processes (None: the CPU count).
    """

    outcome: Callable = None
    runs: Path = Path("runs")
    workers: int | None = None
    _tables: dict = field(default_factory=dict)
    _bodies: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.outcome is None:
            self.outcome = _cached_outcomes()

    def sweep(self, name: str):
        """The results table (pyarrow) of `scenarios/sweeps/NAME.yaml`, run or resumed into
        `runs/NAME` (a finished sweep runs nothing)."""
        if name not in self._tables:
            from dawr_mj.runners.sweep.runner import run_sweep
            from dawr_mj.runners.sweep.spec import load_sweep

            spec = load_sweep(SWEEPS / f"{name}.yaml")
            out = self.runs / spec.label
            report = run_sweep(spec, out=out, workers=self.workers, resume=(out / "sweep.json").exists())
            self._tables[name] = report.table
        return self._tables[name]


def _cached_outcomes() -> Callable:
    cache: dict = {}

    def outcome(name: str, compensators=None, overrides: tuple[str, ...] = ()):
        key = (name, compensators, overrides)
        if key not in cache:
            from dawr_mj.runners.run import run_scenario
            from dawr_mj.spec.loading import load_scenario

            chosen = list(compensators) if compensators is not None else None
            scenario = load_scenario(SCENARIOS / f"{name}.yaml", list(overrides))
            cache[key] = run_scenario(scenario, compensators=chosen, sensitivity=True)  # as `run` does
        return cache[key]

    return outcome


def _blocks() -> dict[str, Block]:
    from dawr_mj.runners.numbers import laws, metrics, runs, studies

    made = [
        Block("paper_5_1", lambda c: runs.paper_table(c.outcome, "paper_position")),
        Block("paper_5_2", lambda c: runs.paper_table(c.outcome, "paper_force")),
        Block("arm_scenarios", lambda c: runs.arm_table(c.outcome)),
        Block("arm_remarks", lambda c: runs.arm_remarks(c.outcome)),
        Block("stops_and_scale", lambda c: runs.stops_and_scale(c.outcome)),
        Block("task_space", lambda c: runs.task_space_table(c.outcome)),
        Block("file_sizes", lambda c: runs.sizes_table(c.outcome)),
        Block("laws", lambda c: laws.laws_table()),
        Block("metric_definitions", lambda c: metrics.definitions_table()),
        Block("headline", lambda c: metrics.headline_example(c.outcome)),
    ]
    made += [Block(name, make, cheap=False, inputs=inputs) for name, make, inputs in studies.STUDIES]
    return {block.name: block for block in made}


BLOCKS: dict[str, Block] = {}


def blocks() -> dict[str, Block]:
    """Every block by name (built on first use: the block modules import only when needed)."""
    if not BLOCKS:
        BLOCKS.update(_blocks())
    return BLOCKS


def sha256(path: Path) -> str:
    """The SHA-256 of what a study's input says: of a YAML file's content (parsed, as canonical
    JSON), so that a comment or a reflow leaves its blocks current; of any other file's bytes."""
    from dawr_mj.artifacts import read_regular

    data = read_regular(Path(path))
    if Path(path).suffix in (".yaml", ".yml"):
        import json

        import yaml

        content = yaml.safe_load(data.decode("utf-8"))
        data = json.dumps(content, sort_keys=True, separators=(",", ":"), default=str).encode("utf-8")
    return hashlib.sha256(data).hexdigest()


def locked_version(package: str, lock: Path | None = None) -> str | None:
    """`package`'s locked version for this Python (default `LOCK`, the runtime pins exported from
    uv.lock: `locked_versions.LOCKED_FILE`), None without a lock or the package."""
    try:
        text = (lock or LOCK).read_text(encoding="utf-8")
    except OSError:
        return None
    return locked_here(text).get(package)


def stamp(block: Block, mujoco_version: str) -> str:
    """The line a study block opens with: the SHA-256 of each input's content (`sha256`) and the
    MuJoCo it ran under."""
    files = ", ".join(f"{path} sha256:{sha256(ROOT / path)}" for path in block.inputs)
    return f"<!-- made by `{COMMAND} --with-studies` under mujoco {mujoco_version} from {files} -->"


def _body(block: Block, context: Context) -> str:
    """The whole text between the block's markers, made once per `context`."""
    if block.name not in context._bodies:
        lines = ["", NOTE]
        if not block.cheap:
            import mujoco

            lines.append(stamp(block, mujoco.__version__))
        context._bodies[block.name] = "\n".join([*lines, "", block.make(context).rstrip("\n"), "", ""])
    return context._bodies[block.name]


@dataclass(frozen=True)
class Stale:
    """A block whose text differs from what it should be: where, and the diff."""

    file: Path
    name: str
    line: int
    diff: list[str]
    hint: str = ""

    def __str__(self) -> str:
        head = f"{self.file}:{self.line}: block '{self.name}' is stale"
        head += f" ({self.hint})" if self.hint else ""
        return "\n".join([head, *self.diff])


def _read(paths: Sequence[Path]) -> dict[Path, tuple[str, dict]]:
    """{path: (text, spans)} for every file, as stored (its line endings kept); one ScenarioError
    for every problem of every file."""
    from dawr_mj.io.markers import named_spans, read_markdown

    found, problems, known = {}, [], blocks()
    for path in paths:
        try:
            text = read_markdown(path)
        except ScenarioError as error:  # a FIFO, a folder, a device: named as such
            problems += error.problems
            continue
        except (OSError, UnicodeDecodeError) as exc:
            reason = getattr(exc, "strerror", None) or str(exc)
            problems.append(Problem(str(path), "", str(path), f"a readable UTF-8 Markdown file ({reason})"))
            continue
        try:
            spans = named_spans(Path(path), text, PREFIX)
        except ScenarioError as error:
            problems += error.problems
            continue
        for name in spans:
            if name not in known:
                problems.append(Problem(str(path), f"{PREFIX}:{name}", name,
                                        f"a block name: one of {', '.join(known)}"))
        found[Path(path)] = (text, spans)
    if problems:
        raise ScenarioError(problems)
    return found


def _line(text: str, start: int) -> int:
    return text.count("\n", 0, start)


def _diff(old: str, new: str) -> list[str]:
    return [line.rstrip("\r\n") for line in difflib.unified_diff(
        old.splitlines(keepends=True), new.splitlines(keepends=True), "README now", "generated", n=0)][2:]


def regenerate(paths: Sequence[Path], *, check: bool = False, with_studies: bool = False,
               only: Sequence[str] | None = None,
               context: Context | None = None) -> tuple[list[Stale], list[Path]]:
    """Make every block of every file in `paths` and compare it with the file's text.

    Returns (the stale blocks, the files written). With `check` nothing is written; otherwise
    each file whose blocks changed is rewritten atomically, after every block of every file was
    made. Study blocks are made only `with_studies`; else they are checked by their stamp.
    `only`: the names of the blocks to make or check (None: all); the others are left as they are.
    """
    from dawr_mj.artifacts import require_writable
    from dawr_mj.io.markers import as_written, replaced, write_markdown

    unknown = sorted(set(only or ()) - set(blocks()))
    if unknown:
        raise ScenarioError([Problem("", "--only", name, f"a block name: one of {', '.join(blocks())}")
                             for name in unknown])
    files = _read(paths)
    if not check:  # the blocks take seconds to minutes: a file they could not be written to is refused first
        for path in files:
            require_writable(path, through_link=True)
    if not SCENARIOS.is_dir():  # a wheel install ships no scenarios: the blocks cannot be made
        raise ScenarioError([Problem(str(SCENARIOS), "", str(SCENARIOS),
                                     f"{COMMAND} makes its blocks from the scenarios of a source checkout "
                                     "(scenarios/ beside dawr_mj/); run it from a checkout")])
    context = context or Context()
    known, stale = blocks(), []
    for path, (text, spans) in files.items():
        new_blocks = {}
        for name, (start, end) in spans.items():
            if only is not None and name not in only:
                continue
            block, old = known[name], text[start:end]
            if block.cheap or with_studies:
                new_blocks[name] = made = _body(block, context)
                made = as_written(text, start, made)  # in the file's line ending
                if made != old:
                    stale.append(Stale(path, name, _line(text, start), _diff(old, made)))
            else:
                hint = _stamp_problem(block, old)
                if hint:
                    stale.append(Stale(path, name, _line(text, start), [], hint))
        files[path] = (text, spans, new_blocks)
    written = []
    if not check:
        for path, (text, spans, new_blocks) in files.items():
            new = replaced(text, spans, new_blocks)
            if new != text:
                write_markdown(path, new)
                written.append(path)
    return stale, written


def _stamp_problem(block: Block, old: str) -> str:
    """Why a study block's stamp does not match today's inputs and lock ("" if it does)."""
    found = STAMP.search(old)
    if found is None:
        return f"no stamp line; regenerate it with `{COMMAND} FILE --with-studies`"
    version = locked_version("mujoco")
    if version is None:
        import mujoco

        version = mujoco.__version__
    expected = stamp(block, version)
    if found[0] == expected:
        return ""
    return (f"made from other inputs or another MuJoCo than today's: its stamp is {found[0]!r}, "
            f"today's would be {expected!r}; regenerate it with `{COMMAND} FILE --with-studies`")
