"""Publishing a suite into the project's README: one command regenerates the README's suite tables.

`dawr-mj suite --readme README.md` runs the suite as usual and then writes, beside that README:

    docs/suite/league.md             the whole league, a section per metric (the suite's league.md)
    docs/figures/suite_heatmap.png   the heatmap (the suite's suite_heatmap.png)
    README.md                        between its markers only: league.md's overshoot and deviation
                                     tables, the link to league.md and the heatmap

The README holds the generated part between `BEGIN` and `END`, each alone on its line, once;
everything outside them is the authors' and stays byte for byte. A README without the markers,
with one of them twice, or with the end before the begin, is refused before the suite runs
(`readme_span`; markers in fenced code blocks do not count), and checked again when it is
written (it may have changed in between); so is a README that is no regular file or could not be
written, with its docs (`check_publishable`). Each file is written atomically
(`artifacts.write_atomic`), the README last, in its own line endings and through a link to it
(`dawr_mj.io.markers`).
"""

from __future__ import annotations

from pathlib import Path

from dawr_mj.errors import Problem, ScenarioError
from dawr_mj.runners.suite.definition import SUITE_VERSION

BEGIN = "<!-- suite:begin -->"
END = "<!-- suite:end -->"
GENERATED_NOTE = "<!-- written by `dawr-mj suite --readme README.md`: change the suite, not this part -->"
LEAGUE_DOC = Path("docs") / "suite" / "league.md"
"""Where the full league table goes, relative to the README's folder (the block links to it)."""
HEATMAP_DOC = Path("docs") / "figures" / "suite_heatmap.png"
README_METRICS = ("overshoot", "tracking_deviation")
"""The metrics the README shows, one table each (league.md has them all)."""


def readme_span(path: Path, text: str) -> tuple[int, int]:
    """(the index just after the BEGIN line, the index of the END line's start) in `text`; a
    `ScenarioError` naming the file when the markers are not there exactly once each, in order."""
    from dawr_mj.io.markers import span

    return span(path, text, BEGIN, END, field="--readme",
                allowed=f"one '{BEGIN}' line and, after it, one '{END}' line around the "
                "generated part of the README's suite section")


def read_readme(path: Path) -> str:
    """The README's text as stored (its line endings kept), its markers checked (`readme_span`); a
    missing or unreadable file is a `ScenarioError` naming it, a FIFO or a folder in its place a
    `NotRegularFile`."""
    from dawr_mj.io.markers import read_markdown

    try:
        text = read_markdown(path)
    except (OSError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ScenarioError([Problem(str(path), "", str(path),
                                     f"--readme needs a readable UTF-8 README ({reason})")]) from None
    readme_span(Path(path), text)
    return text


def check_publishable(readme: Path) -> None:
    """Refuse, before the suite runs, a README `publish` could not write: unreadable, without its
    markers (`read_readme`), in a folder it cannot be rewritten in, or whose docs/ files cannot be
    written (a folder at their name, a file where their folder goes): one line naming the file."""
    from dawr_mj.artifacts import require_writable

    read_readme(readme)
    require_writable(readme, through_link=True)
    for target in (LEAGUE_DOC, HEATMAP_DOC):
        require_writable(Path(readme).parent / target)


def readme_block(suite) -> str:
    """What goes between the markers: per `README_METRICS` the table of league.md's section
    (`league.metric_table`: a row per scenario, a column per law, the best in bold), then the links
    to the full table and the heatmap."""
    from dawr_mj.runners.suite.league import heading, metric_table

    form = "short form" if suite.short else "full form"
    lines = [GENERATED_NOTE, ""]
    for metric in README_METRICS:
        lines += [f"**{heading(metric)}** (suite version {SUITE_VERSION}, {form}; y: the output's unit; "
                  "`NAME+tanh`: NAME with the smoothed friction estimate; `(best)`: the law to its left at "
                  "its best setting; bold: the best law)", "", *metric_table(suite, metric), ""]
    league = LEAGUE_DOC.as_posix()
    lines += [f"Every metric, the settings and the scenarios: [{league}]({league}).",
              "", f"![benchmark suite: distance from the twin]({HEATMAP_DOC.as_posix()})", ""]
    return "\n".join(lines)


def publish(suite, written: Path, readme: Path) -> list[Path]:
    """Copy the suite's league.md and heatmap from the folder `written` to the README's docs and
    replace the README's generated part (`markers.replaced`: the rest of it byte for byte, through
    a link to it); returns the paths written (the README last)."""
    from dawr_mj.artifacts import write_atomic
    from dawr_mj.io.markers import replaced, write_markdown
    from dawr_mj.runners.suite.table import HEATMAP, LEAGUE_MD

    readme = Path(readme)
    text = read_readme(readme)  # again: the README may have changed while the suite ran
    root = readme.parent
    targets = [(written / LEAGUE_MD, root / LEAGUE_DOC), (written / HEATMAP, root / HEATMAP_DOC)]
    for source, target in targets:
        target.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(target, source.read_bytes())
    block = "\n" + readme_block(suite)
    write_markdown(readme, replaced(text, {"suite": readme_span(readme, text)}, {"suite": block}))
    return [target for _, target in targets] + [readme]
