"""The numbers README quotes from runs are what the code gives today (`dawr-mj numbers`).

The run blocks are made again here from the session's shared runs (`shipped_outcome`, which
other tests fill too); the study blocks are checked by their stamps, which hash their specs and
scenarios and name the MuJoCo version (against `uv.lock`).
"""

from __future__ import annotations

import re
import shutil

import pytest

from tests.conftest import ROOT, run_cli, shipped_outcome

README = ROOT / "README.md"


def _shared(name: str, compensators: tuple[str, ...] | None = None):
    """`shipped_outcome` called as the other tests call it: functools.cache keys on the arguments
    as given, so `(name,)` and `(name, None)` would be two runs."""
    return shipped_outcome(name) if compensators is None else shipped_outcome(name, compensators)


@pytest.fixture(scope="module")
def context():
    from dawr_mj.runners.numbers.blocks import Context

    return Context(outcome=_shared)


@pytest.mark.slow
def test_every_block_of_readme_is_current(context):
    from dawr_mj.runners.numbers.blocks import regenerate

    stale, written = regenerate([README], check=True, context=context)
    assert written == []
    assert stale == [], "\n".join(map(str, stale)) + "\nregenerate with `dawr-mj numbers README.md`"


def test_the_block_of_sec_5_1_is_current(context):
    """The fast lane's part of the test above: one block, from one run of seconds."""
    from dawr_mj.runners.numbers.blocks import regenerate

    assert regenerate([README], check=True, context=context, only=["paper_5_1"]) == ([], [])


def test_readme_holds_every_block():
    from dawr_mj.io.markers import named_spans
    from dawr_mj.runners.numbers.blocks import PREFIX, blocks

    spans = named_spans(README, README.read_text(encoding="utf-8"), PREFIX)
    assert set(spans) == set(blocks())


def _edited(text: str, name: str) -> str:
    """`text` with the first number of block `name`'s first table row changed."""
    begin = text.index(f"<!-- numbers:{name}:begin -->")
    row = text.index("\n| ", text.index("|---", begin))
    cell = re.compile(r"\d+\.\d+").search(text, row)
    changed = str(float(cell[0]) + 1.0)
    return text[:cell.start()] + changed + text[cell.end():]


@pytest.mark.slow
def test_check_fails_naming_the_block_whose_number_was_edited(context, tmp_path):
    from dawr_mj.runners.numbers.blocks import regenerate

    readme = tmp_path / "README.md"
    readme.write_text(_edited(README.read_text(encoding="utf-8"), "task_space"), encoding="utf-8")
    before = readme.read_bytes()
    stale, written = regenerate([readme], check=True, context=context)
    assert [block.name for block in stale] == ["task_space"]
    assert written == [] and readme.read_bytes() == before
    message = str(stale[0])
    assert message.startswith(f"{readme}:") and "block 'task_space' is stale" in message
    assert any(line.startswith("-") for line in stale[0].diff)
    assert any(line.startswith("+") for line in stale[0].diff)
    # without --check the block is written back as the code makes it, the rest untouched
    stale, written = regenerate([readme], context=context)
    assert written == [readme] and readme.read_text(encoding="utf-8") == README.read_text(encoding="utf-8")


def test_a_changed_spec_makes_its_study_block_stale(tmp_path, monkeypatch):
    import dawr_mj.runners.numbers.blocks as numbers

    block = next(b for b in numbers.blocks().values() if not b.cheap)
    root = tmp_path / "checkout"
    for path in [*block.inputs, "dawr_mj/locked.txt"]:
        (root / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / path, root / path)
    monkeypatch.setattr(numbers, "ROOT", root)
    monkeypatch.setattr(numbers, "LOCK", root / "dawr_mj/locked.txt")
    text = README.read_text(encoding="utf-8")
    begin, end = f"<!-- numbers:{block.name}:begin -->", f"<!-- numbers:{block.name}:end -->"
    doc = tmp_path / "doc.md"
    doc.write_text(text[text.index(begin):text.index(end) + len(end)] + "\n", encoding="utf-8")
    context = numbers.Context(outcome=_no_runs)
    assert numbers.regenerate([doc], check=True, context=context)[0] == []
    with (root / block.inputs[0]).open("a", encoding="utf-8") as spec:
        spec.write("# one more comment\n")  # a comment: the content, and so the block, stay
    assert numbers.regenerate([doc], check=True, context=context)[0] == []
    with (root / block.inputs[0]).open("a", encoding="utf-8") as spec:
        spec.write("one_more_key: 1\n")
    stale, _ = numbers.regenerate([doc], check=True, context=context)
    assert [s.name for s in stale] == [block.name]
    assert "today's would be" in str(stale[0]) and "--with-studies" in str(stale[0])
    locked = root / "dawr_mj/locked.txt"
    locked.write_text(locked.read_text().replace("mujoco==", "mujoco==0."), encoding="utf-8")
    shutil.copy(ROOT / block.inputs[0], root / block.inputs[0])
    stale, _ = numbers.regenerate([doc], check=True, context=context)
    assert [s.name for s in stale] == [block.name] and "under mujoco 0." in str(stale[0])


def _no_runs(name, compensators=None):
    raise AssertionError(f"a stamp check ran {name}")


@pytest.mark.slow
def test_a_sensitive_row_gets_a_footnote_mark():
    """panda_force_wall's uncompensated arm crashes into the wall: its row is sensitive, DAW's not."""
    from dawr_mj.runners.numbers.runs import SENSITIVE_MARK, SENSITIVE_NOTE, task_space_table

    outcome = _shared("panda_force_wall")
    assert outcome.sensitivity.sensitive_rows() == ["none"]
    text = task_space_table(_shared)
    assert re.search(rf"^\| none {SENSITIVE_MARK} \| ", text, re.MULTILINE)
    assert re.search(r"^\| daw \| ", text, re.MULTILINE) and text.endswith(SENSITIVE_NOTE)


@pytest.mark.parametrize(("text", "says"), [
    ("<!-- numbers:task_space:begin -->\n", "0 '<!-- numbers:task_space:end -->'"),
    ("<!-- numbers:nope:begin -->\n<!-- numbers:nope:end -->\n",
     "got 'nope'; a block name: one of paper_5_1"),
    ("<!-- numbers:task_space:end -->\n<!-- numbers:task_space:begin -->\n", "the end first"),
    ("<!-- numbers: task_space begin -->\n", "alone on its line"),
])
def test_bad_markers_are_refused_naming_the_file_and_marker(tmp_path, text, says):
    doc = tmp_path / "doc.md"
    doc.write_text("# doc\n" + text, encoding="utf-8")
    before = doc.read_bytes()
    proc = run_cli("numbers", str(doc))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(f"error: {doc}: field ") and says in proc.stderr, proc.stderr
    assert doc.read_bytes() == before


def test_a_missing_file_is_refused_before_anything_runs(tmp_path):
    proc = run_cli("numbers", str(tmp_path / "nowhere.md"), "--check")
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"error: {tmp_path / 'nowhere.md'}: a readable UTF-8 Markdown file")


def test_an_unknown_block_in_only_is_refused(tmp_path):
    proc = run_cli("numbers", str(README), "--check", "--only", "task_space,nope")
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: field '--only': got 'nope'; a block name: one of paper_5_1, ")
