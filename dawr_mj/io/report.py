"""report.html: one self-contained page per run (and per compare), beside the files it shows.

Its sections: the scenario's name and description and what ran; the headline (per law the few
numbers that tell the laws apart, the best of each marked, then the saturating joints) and, folded
below it, every metric of every row (`dawr_mj.io.report_tables`); the figures, embedded as data
URIs so that the one file travels alone (up to `EMBED_LIMIT` of them; above it, and for a PDF,
linked by relative paths to the files in the same folder, as the page then says); the scenario as
run (the source file's text, the `--set` overrides, the validated scenario with every default
filled in); where the run came from (run_info.json without its times); the files; how to replay
the recording.

No scripts and nothing fetched from elsewhere: plain HTML and one <style> block, laid out to fit
a 1400 px window without scrolling sideways (the full table scrolls inside its own box). Every
string that comes from the scenario, the command line or the machine is HTML-escaped. The page
depends on the run alone (the start and end times stay in run_info.json): the same run gives
the same bytes.
"""

from __future__ import annotations

import base64
import html
import shlex
from pathlib import Path

import yaml

from dawr_mj.analysis.outcome import ScenarioOutcome
from dawr_mj.artifacts import write_atomic
from dawr_mj.conventions import TWIN
from dawr_mj.io.locked_versions import describe
from dawr_mj.io.report_tables import full_table, headline_tables

REPORT_FILE = "report.html"
EMBED_LIMIT = 8 * 2**20
"""[bytes] The most figure data (base64 text) a page embeds: 8 MB, which a browser opens at once
and a mail still carries (a run's PNGs are 0.2 to 2 MB); above it every figure is linked."""
_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 84em; padding: 0 1em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.6em 0; }
caption { text-align: left; font-weight: bold; padding: 0.2em 0; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.5em; text-align: right; vertical-align: top; }
th { background: #f4f4f4; font-weight: 600; } td.name, th.name { text-align: left; }
td.best { font-weight: bold; background: #e3f4e1; } tr.twin td { color: #666; font-style: italic; }
tbody.comp { border-top: 2px solid #999; }
.unit { color: #777; font-size: 0.85em; font-weight: normal; } .bad { color: #b00; }
.wide { overflow-x: auto; } .wide table { font-size: 0.8em; }
.wide th { vertical-align: bottom; } .wide td { white-space: nowrap; }
ul.notes { font-size: 0.85em; color: #444; }
summary { cursor: pointer; margin: 0.6em 0; }
pre { background: #f7f7f7; border: 1px solid #ddd; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }  /* never upscaled */
figure.overlay { max-width: 70em; } figcaption { font-size: 0.85em; color: #444; }
div.joints { display: flex; flex-wrap: wrap; gap: 0 2em; }
div.laws { display: grid; grid-template-columns: repeat(2, minmax(0, 1fr)); gap: 0 1.5em; }
dl { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1em; } dt { font-weight: bold; }
dd { margin: 0; overflow-wrap: anywhere; }
"""


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def write_report(
    outcome: ScenarioOutcome, path: Path, *, files: list[str], info: dict | None, out_dir: Path
) -> Path:
    """Write `render_report(...)` to `path` atomically, the figures among `files` read from beside
    it; returns `path`."""
    page = render_report(outcome, files=files, info=info, out_dir=out_dir, beside=Path(path).parent)
    write_atomic(path, page.encode("utf-8"))
    return Path(path)


def render_report(outcome: ScenarioOutcome, *, files: list[str], info: dict | None, out_dir: Path,
                  beside: Path | None = None, embed_limit: int = EMBED_LIMIT) -> str:
    """The page for `outcome`, whose folder `out_dir` holds `files` (names) beside it; `info` is
    the run's `run.run_info`, or None. The figures are read from `beside` (default `out_dir`: a
    run writes them to a staging folder first) and embedded up to `embed_limit` bytes."""
    scenario = outcome.experiment.scenario
    command = info.get("command", []) if info else []
    title = f"{scenario.name}: dawr-mj {command[1]}" if len(command) > 1 else scenario.name
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        f'<head>\n<meta charset="utf-8">\n<title>{_e(title)}</title>\n<style>{_STYLE}</style>\n</head>',
        "<body>",
        f"<h1>{_e(scenario.name)}</h1>",
        f"<p>{_e(scenario.description)}</p>" if scenario.description else "",
        _summary(outcome),
        "<h2>Headline</h2>",
        headline_tables(outcome),
        full_table(outcome),
        "<h2>Figures</h2>",
        _figures(outcome, files, Path(beside if beside is not None else out_dir), embed_limit),
        "<h2>Scenario as run</h2>",
        _scenario(outcome, info),
        "<h2>Provenance</h2>",
        _provenance(info),
        "<h2>Files and replay</h2>",
        _files_and_replay(files, out_dir),
        "</body>",
        "</html>",
    ]
    return "\n".join(part for part in parts if part) + "\n"


def _summary(outcome: ScenarioOutcome) -> str:
    exp, result = outcome.experiment, outcome.result
    names, units = outcome.output_names, exp.output.units
    release = result.release_time
    rows = [
        ("robot", f"{exp.model.nv} joints: {', '.join(exp.model.joint_names)}"),
        ("duration", f"{exp.scenario.duration:g} s in {exp.steps} plant steps of {exp.timestep:g} s"
                     f" (control period {exp.control_period:g} s)"),
        ("outputs", ", ".join(f"{n} [{u}]" for n, u in zip(names, units, strict=True))),
        ("compensators", ", ".join([*result.traces, f"{TWIN} (the twin: actuators without limits)"])),
        ("release time", "none (step overshoot)" if release is None else f"{release:g} s"),
    ]
    parity = exp.parity
    if parity is not None:
        rows.append(("model parity", f"Pinocchio vs MuJoCo, {parity.samples} random states: max |dM| = "
                                     f"{parity.inertia:.1e}, max |d(C qd)| = {parity.coriolis:.1e}, "
                                     f"max |dG| = {parity.gravity:.1e}"))
    return _dl(rows)


def _dl(rows: list[tuple[str, str]]) -> str:
    items = "\n".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in rows)
    return f"<dl>\n{items}\n</dl>"


def _figures(outcome: ScenarioOutcome, files: list[str], folder: Path, embed_limit: int) -> str:
    """The overlay at the page's width, each law's figure two to a row; embedded as data URIs
    while their base64 text stays within `embed_limit` bytes, else (and for a PDF) linked."""
    captions = {"overlay": "every compensator together"}
    captions.update({label: f"{label} beside the unsaturated twin" for label in outcome.result.traces})
    shown = [name for name in files if Path(name).suffix in _FIGURE_SUFFIXES and Path(name).stem in captions]
    if not shown:
        return "<p>No figures.</p>"
    data = {name: base64.b64encode((folder / name).read_bytes()).decode("ascii")
            for name in shown if Path(name).suffix in _MEDIA_TYPES}
    size = sum(map(len, data.values()))
    embedded = size <= embed_limit
    notes = []
    if not embedded:
        notes.append(f"The figures ({_megabytes(size)}) are more than this page embeds "
                     f"({_megabytes(embed_limit)}): they are linked to the files beside it, so keep the page "
                     "in its folder.")
    elif data:
        notes.append(f"The figures are embedded ({_megabytes(size)}): this file alone shows them; the same "
                     "files are beside it.")
    if len(data) < len(shown):
        notes.append("The PDFs are linked to the files beside this page: browsers do not show a PDF "
                     "inside one.")
    notes.append("Per output: y against y_d, the controller state x_c, u (band) and sat(u) (dashed).")
    note = "\n".join(f"<p>{_e(text)}</p>" for text in notes)

    def figure(name: str) -> str:
        stem = Path(name).stem
        inline = embedded and name in data
        source = f"data:{_MEDIA_TYPES[Path(name).suffix]};base64,{data[name]}" if inline else name
        kind = "overlay" if stem == "overlay" else "law"
        return (f'<figure class="{kind}">\n{_figure_view(name, source, captions[stem])}\n'
                f"<figcaption><code>{_e(name)}</code>: {_e(captions[stem])}</figcaption>\n</figure>")

    overlays = [figure(name) for name in shown if Path(name).stem == "overlay"]
    laws = [figure(name) for name in shown if Path(name).stem != "overlay"]
    grid = ['<div class="laws">', *laws, "</div>"] if laws else []
    return "\n".join([note, *overlays, *grid])


_FIGURE_SUFFIXES = (".png", ".svg", ".pdf")
_MEDIA_TYPES = {".png": "image/png", ".svg": "image/svg+xml"}
"""The figure formats a page shows in an <img>, and the media type of their data URI."""


def _megabytes(size: int) -> str:
    return f"{size / 2**20:.1f} MB"


def _figure_view(name: str, source: str, caption: str) -> str:
    """An image for PNG and SVG (`source`: the file's name or its data URI); a link for a PDF."""
    if name.endswith(".pdf"):
        return f'<a href="{_e(name)}">{_e(name)} (PDF)</a>'
    return f'<img src="{_e(source)}" alt="{_e(caption)}">'


def _scenario(outcome: ScenarioOutcome, info: dict | None) -> str:
    scenario = outcome.experiment.scenario
    parts = []
    source = Path(scenario.source) if scenario.source else None
    if source is not None and source.is_file():
        digest = info.get("source_sha256") if info else None
        parts.append(f"<p>Source file <code>{_e(scenario.source)}</code>"
                     + (f" (SHA-256 <code>{_e(digest)}</code>)" if digest else "") + ":</p>")
        parts.append(f"<pre>{_e(source.read_text(encoding='utf-8'))}</pre>")
    else:
        parts.append("<p>No source file (the scenario was built in Python).</p>")
    overrides = info.get("overrides") if info else None
    if overrides:
        items = "\n".join(f"<li><code>--set {_e(o)}</code></li>" for o in overrides)
        parts.append(f"<p>Overrides applied to it, in order:</p>\n<ul>\n{items}\n</ul>")
    elif info is not None:
        parts.append("<p>No <code>--set</code> overrides.</p>")
    validated = yaml.safe_dump(scenario.model_dump(mode="json", exclude={"source"}), sort_keys=False)
    parts.append("<details>\n<summary>The validated scenario, every field (defaults filled in)</summary>\n"
                 f"<pre>{_e(validated)}</pre>\n</details>")
    return "\n".join(parts)


def _provenance(info: dict | None) -> str:
    if info is None:
        return "<p>No run_info (written through the Python API without it).</p>"
    rows = [
        ("command", shlex.join(info.get("command", []))),
        ("python", info.get("python", "")),
        ("platform", info.get("platform", "")),
    ]
    rows += [(name, version or "not installed") for name, version in info.get("versions", {}).items()]
    if "lock" in info:
        rows.append(("against the lock", describe(info["lock"])))
    return (_dl(rows) + "\n<p>The start and end times are in <code>run_info.json</code> (kept off this page, "
            "which depends on the run alone).</p>")


def _files_and_replay(files: list[str], out_dir: Path) -> str:
    items = "\n".join(f'<li><a href="{_e(name)}">{_e(name)}</a></li>' for name in files)
    folder = Path(out_dir).absolute()
    if any(name.endswith(".rrd") for name in files):
        replay = (f"<p>Replay the recording in the rerun viewer:</p>\n"
                  f"<pre>dawr-mj replay {_e(shlex.quote(str(folder)))}</pre>")
    else:
        replay = "<p>No recording (made with <code>--no-rerun</code>): run again without it for one.</p>"
    return f"<ul>\n{items}\n</ul>\n{replay}"
