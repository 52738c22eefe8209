"""What a person reads in a generated report: grippers, preshapes and outcomes by label (no
``c0``, no ``parallel_jaw``, no ``failure_missed`` in a heading or a header), and tables narrow
enough for a 1400 px page even with a hand of four preshapes beside the parallel jaw."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from grasplens.database import open_run, write_batch
from grasplens.explain.labels import (
    context_label,
    grasp_label,
    gripper_label,
    hand_label,
    preshape_label,
)
from grasplens.report import write_simulation_report

from .conftest import CONTEXTS, OBJECT_SPEC, make_rows

#: The page's usable width: the body is 1400 px wide at most, with 2 em of padding each side.
PAGE_WIDTH = 1400 - 2 * 32
SDH_PRESHAPES = ("cpar", "cparsmall", "cball", "ccyl")


def _database(out: Path, gripper: str, preshapes: tuple[str, ...]) -> Path:
    config = {"objects": [OBJECT_SPEC], "contexts": list(CONTEXTS), "hypotheses": 10, "seed": 3,
              "gripper": gripper, "preshapes": list(preshapes)}  # fmt: skip
    open_run(out, config)
    for preshape in preshapes:
        write_batch(out, [{**row, "gripper": gripper} for row in make_rows(preshape=preshape)])
    return out


class _Page(HTMLParser):
    """Headings, header cells and the tables of a page (each table: rows of (tag, text))."""

    def __init__(self) -> None:
        super().__init__()
        self.headings: list[str] = []
        self.headers: list[str] = []
        self.tables: list[list[list[tuple[str, str, int]]]] = []
        self._tag: str | None = None
        self._text = ""
        self._span = 1

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "table":
            self.tables.append([])
        elif tag == "tr" and self.tables:
            self.tables[-1].append([])
        if tag in ("h2", "h3", "th", "td"):
            self._tag, self._text = tag, ""
            self._span = int(dict(attrs).get("colspan") or 1)

    def handle_data(self, data: str) -> None:
        if self._tag is not None:
            self._text += data

    def handle_endtag(self, tag: str) -> None:
        if tag != self._tag:
            return
        if tag in ("h2", "h3"):
            self.headings.append(self._text)
        else:
            if tag == "th":
                self.headers.append(self._text)
            self.tables[-1][-1].append((tag, self._text, self._span))
        self._tag = None


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> _Page:
    folder = tmp_path_factory.mktemp("labels")
    jaw = _database(folder / "jaw", "parallel_jaw", ("c0",))
    hand = _database(folder / "hand", "sdh", SDH_PRESHAPES)
    path = write_simulation_report([jaw, hand], folder / "report.html", load_object_meshes=False)
    parsed = _Page()
    parsed.feed(path.read_text(encoding="utf-8"))
    return parsed


def test_headings_and_headers_name_grippers_and_preshapes_by_label(page: _Page) -> None:
    shown = page.headings + page.headers
    for raw in ("c0", "parallel_jaw", "sdh", "failure_missed", "object_collision", "n_outcome"):
        found = [text for text in shown if re.search(rf"\b{raw}\b", text)]
        assert not found, (raw, found)
    assert "box · parallel jaw, fully open (jaw)" in page.headings
    assert "box · three-finger hand, spherical (cball) (hand)" in page.headings
    for label in ("fully open", "three-finger hand", "cylindrical (ccyl)", "missed", "dropped"):
        assert label in page.headers, label


def _width(text: str, wraps: bool) -> float:
    """Pixels a cell needs at the report's 0.9 em (about 7.5 px a character) and padding;
    a header wraps at spaces, so its longest word is what it needs."""
    longest = max(text.split(), key=len) if wraps and text.split() else text
    return 7.5 * len(longest) + 20


def test_every_table_fits_a_1400_px_page(page: _Page) -> None:
    for table in page.tables:
        widths: dict[int, float] = {}
        for row in table:
            column = 0
            for tag, text, span in row:
                need = _width(text, wraps=tag == "th")
                if span == 1:
                    widths[column] = max(widths.get(column, 0.0), need)
                column += span
        total = sum(widths.values())
        caption = table[0][0][1] if table and table[0] else "?"
        assert total <= PAGE_WIDTH, (caption, total, len(widths))


def test_labels_of_the_stored_names():
    assert gripper_label("parallel_jaw") == "parallel jaw"
    assert preshape_label("parallel_jaw", "c0") == "fully open"
    assert hand_label("sdh", "cball") == "three-finger hand, spherical (cball)"
    assert context_label("table:0") == "on a table, stable pose 0"
    assert context_label("free_float") == "free-floating"
    # A name with no label is shown as it is: a user's gripper, a context file's name.
    assert gripper_label("my_hand") == "my hand" and preshape_label("my_hand", "wide") == "wide"
    assert context_label("table") == "table" and context_label("on-the-shelf") == "on-the-shelf"
    assert (
        grasp_label("blob/soft_hand/open/table:0/14")
        == "grasp 14 of blob, soft hand (open), on a table, stable pose 0"
    )
    assert grasp_label("metrics.csv/3") == "metrics.csv/3"  # a photo's row: no simulated grasp


def test_every_outcome_has_a_column_in_the_outcome_counts_table():
    # outcome_counts_table shows only the outcomes OUTCOME_HEADERS names: a new outcome without
    # a header would silently vanish from every report.
    from grasplens.outcomes import OUTCOMES
    from grasplens.report.outcomes import OUTCOME_HEADERS

    assert tuple(OUTCOME_HEADERS) == OUTCOMES
    assert len(set(OUTCOME_HEADERS.values())) == len(OUTCOMES)
