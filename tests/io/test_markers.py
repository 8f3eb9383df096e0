"""Generated parts of Markdown files (`dawr_mj.io.markers`): found exactly, replaced alone."""

from pathlib import Path

import pytest

from dawr_mj.errors import ScenarioError
from dawr_mj.io.markers import as_written, named_spans, replaced, span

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


def test_crlf_lines_keep_their_bytes_and_the_generated_part_takes_the_file_s_line_ending():
    text = "# t\r\n<!-- numbers:a:begin -->\r\nold\r\n<!-- numbers:a:end -->\r\nlone\rcr\r\n"
    spans = named_spans(Path("doc.md"), text, "numbers")
    assert [text[start:end] for start, end in spans.values()] == ["old\r\n"]
    assert replaced(text, spans, {"a": "new\nlines\n"}) == text.replace("old\r\n", "new\r\nlines\r\n")
    assert as_written(text, spans["a"][0], "x\ny\n") == "x\r\ny\r\n"
    assert as_written(DOC, named_spans(Path("doc.md"), DOC, "numbers")["a"][0], "x\r\ny\n") == "x\ny\n"


FENCED = """# markers, documented
```markdown
<!-- numbers:a:begin -->
<!-- numbers:nope:begin -->
```
   ~~~~ text
<!-- suite:begin -->
```
~~~
<!-- not:closed -->
~~~~
<!-- numbers:a:begin -->
real
<!-- numbers:a:end -->
<!-- suite:begin -->
<!-- suite:end -->
"""


def test_markers_in_fenced_code_blocks_are_examples_not_markers():
    spans = named_spans(Path("doc.md"), FENCED, "numbers")
    assert [FENCED[start:end] for start, end in spans.values()] == ["real\n"]
    start, end = span(Path("doc.md"), FENCED, "<!-- suite:begin -->", "<!-- suite:end -->", field="--readme",
                      allowed="one pair")
    assert FENCED[start:end] == ""


def test_an_unclosed_fence_hides_the_markers_after_it_and_the_error_says_so():
    text = "```\n<!-- suite:begin -->\n<!-- suite:end -->\n"
    with pytest.raises(ScenarioError) as error:
        span(Path("doc.md"), text, "<!-- suite:begin -->", "<!-- suite:end -->", field="--readme",
             allowed="one pair")
    assert str(error.value).endswith("; one pair (2 marker lines in fenced code blocks do not count)")
    inline = "```a`\n<!-- suite:begin -->\n<!-- suite:end -->\n"  # a backtick in the info: inline code
    assert span(Path("doc.md"), inline, "<!-- suite:begin -->", "<!-- suite:end -->", field="f",
                allowed="a") == (len(inline) - len("<!-- suite:end -->\n"),) * 2
