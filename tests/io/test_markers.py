"""Generated parts of Markdown files (`dawr_mj.io.markers`): found exactly, replaced alone."""

from pathlib import Path

import pytest

from dawr_mj.errors import ScenarioError
from dawr_mj.io.markers import named_spans, replaced

DOC = """# title
<!-- numbers:a:begin -->
old a
<!-- numbers:a:end -->
between
  <!-- numbers:b:begin -->
old b
<!-- numbers:b:end -->
<!-- suite:begin -->
"""


def test_named_spans_finds_each_pair_and_replaced_keeps_everything_else():
    spans = named_spans(Path("doc.md"), DOC, "numbers")
    assert list(spans) == ["a", "b"]
    assert [DOC[start:end] for start, end in spans.values()] == ["old a\n", "old b\n"]
    new = replaced(DOC, spans, {"b": "new b\n"})
    assert new == DOC.replace("old b\n", "new b\n")
    assert replaced(DOC, spans, {}) == DOC


@pytest.mark.parametrize(("text", "says"), [
    ("<!-- numbers:a:begin -->\n<!-- numbers:b:begin -->\n<!-- numbers:a:end -->\n<!-- numbers:b:end -->\n",
     "field 'numbers:b': got \"inside the block 'numbers:a'\"; blocks one after the other, never nested"),
    ("<!-- numbers:a:begin -->\n<!-- numbers:a:end -->\n<!-- numbers:a:end -->\n",
     "got \"1 '<!-- numbers:a:begin -->' and 2 '<!-- numbers:a:end -->'\""),
    ("<!--numbers:a:begin-->\n", "field 'line 1': got '<!--numbers:a:begin-->'"),
])
def test_bad_markers_are_one_error_naming_the_file(text, says):
    with pytest.raises(ScenarioError) as error:
        named_spans(Path("doc.md"), text, "numbers")
    assert str(error.value).startswith("doc.md: field ") and says in str(error.value), str(error.value)
