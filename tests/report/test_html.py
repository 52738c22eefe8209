"""The HTML building blocks: everything escaped, images embedded, files written atomically."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.report import (
    ReportError,
    Section,
    image_html,
    paragraph_html,
    render_report,
    table_html,
    write_report,
)
from grasplens.report.plots import PNG_SIGNATURE

EVIL = "<script>alert('x')</script>"
TINY_PNG = PNG_SIGNATURE + b"rest-of-file"


def test_table_escapes_labels_cells_and_caption() -> None:
    df = pd.DataFrame({EVIL: [EVIL, "a & b"]}, index=pd.Index([EVIL, "i"], name=EVIL))
    text = table_html(df, index=True, caption=EVIL)
    assert "<script>" not in text
    assert text.count("&lt;script&gt;") == 5  # column, index name, index value, cell, caption
    assert "a &amp; b" in text


def test_table_formats_floats_and_missing_values() -> None:
    df = pd.DataFrame({"rate": [0.12345, np.nan], "n": [3, 4]})
    text = table_html(df, float_format="{:.1%}", na_rep="n/a")
    assert "<td>12.3%</td>" in text
    assert "<td>n/a</td>" in text
    assert "<td>4</td>" in text
    assert "<td>0.123</td>" in table_html(df.iloc[:1])  # default 3 significant digits
    assert "<td>0.12</td>" in table_html(df.iloc[:1], float_format=lambda v: f"{v:.2f}")


def test_table_merges_multiindex_headers_under_the_same_parent() -> None:
    columns = pd.MultiIndex.from_tuples(
        [("pg70", "a", "x"), ("pg70", "a", "y"), ("pg70", "b", "x"), ("sdh", "a", "x")]
    )
    text = table_html(pd.DataFrame([[1, 2, 3, 4]], columns=columns))
    assert '<th colspan="3">pg70</th><th>sdh</th>' in text
    assert '<th colspan="2">a</th><th>b</th><th>a</th>' in text
    assert "<th>x</th><th>y</th><th>x</th><th>x</th>" in text


def test_image_is_a_base64_data_uri_with_escaped_alt_and_caption() -> None:
    text = image_html(TINY_PNG, alt=EVIL, caption=EVIL)
    assert 'src="data:image/png;base64,iVBORw0KGg' in text
    assert "<script>" not in text


def test_image_refuses_bytes_that_are_not_png() -> None:
    with pytest.raises(ReportError, match="image 'fig' is not a PNG"):
        image_html(b"GIF89a....", alt="fig")


def test_report_has_title_meta_contents_and_sections_in_order() -> None:
    sections = [Section("First", paragraph_html("one")), Section(EVIL, "<p>two</p>")]
    text = render_report(EVIL, sections, meta={"seed": 3, EVIL: {"nested": EVIL}})
    assert text.startswith("<!DOCTYPE html>")
    assert "<script>" not in text
    assert text.index("<h2>First</h2>") < text.index("<p>two</p>")
    assert 'href="#s0-first"' in text and 'id="s0-first"' in text
    assert "<dt>seed</dt><dd>3</dd>" in text
    assert "<style>" in text and "<link" not in text


def test_note_paragraph_is_marked_and_escaped() -> None:
    assert paragraph_html("a < b", note=True) == '<p class="note">a &lt; b</p>'


def test_write_report_replaces_the_file_and_leaves_no_temp_file(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "report.html"
    write_report(path, "old", [], {})
    assert write_report(path, "new", [Section("S", "")], {}) == path
    assert "<title>new</title>" in path.read_text(encoding="utf-8")
    assert [p.name for p in path.parent.iterdir()] == ["report.html"]


def test_write_report_wraps_os_errors(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(ReportError, match="cannot write report"):
        write_report(tmp_path / "file" / "report.html", "t", [], {})
