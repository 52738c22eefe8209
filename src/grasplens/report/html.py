"""A self-contained HTML report: one file with inline CSS and PNGs as base64 data URIs.

The report opens offline and needs no JavaScript. It is a title, a metadata block and a list
of :class:`Section` values rendered in order, so a new analysis adds a function that returns
sections and nothing here changes. Every piece of text from data (names, table cells, captions)
is escaped by the helpers; :attr:`Section.html` is trusted markup and should be built from
:func:`table_html`, :func:`image_html` and :func:`paragraph_html`. Not for building figures
(:mod:`grasplens.report.plots`) or reading databases.
"""

from __future__ import annotations

import base64
import html
import json
import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import pandas as pd

from grasplens._files import write_atomic
from grasplens._numbers import UNDEFINED
from grasplens.errors import ReportError
from grasplens.figures import PNG_SIGNATURE

__all__ = [
    "CSS",
    "Section",
    "escape",
    "image_html",
    "paragraph_html",
    "render_report",
    "table_html",
    "write_report",
]

CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 0 auto;
  max-width: 1400px; padding: 1.5em 2em; color: #222; line-height: 1.4; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em;
  margin-top: 2em; } h3 { margin-top: 1.4em; }
div.table-scroll { overflow-x: auto; max-width: 100%; margin: 0.8em 0; }
table { border-collapse: collapse; margin: 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f2f2; text-align: center; }
tbody th { text-align: left; white-space: nowrap; }
td { white-space: nowrap; }
td.prose { text-align: left; white-space: normal; }
caption { caption-side: top; text-align: left; font-weight: 600; padding-bottom: 0.3em; }
figure { margin: 1em 0; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; }
dl.meta { display: grid; grid-template-columns: max-content auto; gap: 0.2em 1em;
  font-size: 0.9em; } dl.meta dt { font-weight: 600; } dl.meta dd { margin: 0; }
pre { background: #f7f7f7; padding: 0.5em; overflow-x: auto; font-size: 0.85em; }
p.note { color: #8a5a00; background: #fff8e6; padding: 0.3em 0.6em;
  border-left: 3px solid #e0a800; }
nav ol { font-size: 0.95em; }
""".strip()


@dataclass(frozen=True)
class Section:
    """One titled part of a report.

    title : plain text (escaped when rendered).
    html : trusted markup of the body, built with the helpers of this module.
    """

    title: str
    html: str


def escape(value: object) -> str:
    """``str(value)`` with ``& < > " '`` escaped, safe in element text and attribute values."""
    return html.escape(str(value), quote=True)


def paragraph_html(text: str, *, note: bool = False) -> str:
    """A paragraph of plain text; ``note=True`` styles it as a warning note."""
    cls = ' class="note"' if note else ""
    return f"<p{cls}>{escape(text)}</p>"


Formatter: TypeAlias = str | Callable[[float], str]


def _cell(value: Any, float_format: Formatter, na_rep: str) -> str:
    if value is None or (isinstance(value, float) and np.isnan(value)) or value is pd.NA:
        return escape(na_rep)
    if isinstance(value, (float, np.floating)):
        text = float_format(float(value)) if callable(float_format) else float_format.format(value)
        return escape(text)
    return escape(value)


def _header_rows(columns: pd.Index, index_names: Sequence[Any] | None) -> list[str]:
    """Header rows; on a MultiIndex, equal neighbouring labels of a level share one cell."""
    levels = columns.nlevels
    tuples = [c if isinstance(c, tuple) else (c,) for c in columns]
    rows = []
    for level in range(levels):
        cells: list[str] = []
        if index_names is not None:
            if level == levels - 1:
                cells.extend(f"<th>{escape('' if n is None else n)}</th>" for n in index_names)
            else:
                cells.extend("<th></th>" for _ in index_names)
        last = level == levels - 1
        i = 0
        while i < len(tuples):
            j = i + 1
            # Upper levels merge only under the same parent labels, so spans nest properly.
            while not last and j < len(tuples) and tuples[j][: level + 1] == tuples[i][: level + 1]:
                j += 1
            span = f' colspan="{j - i}"' if j - i > 1 else ""
            cells.append(f"<th{span}>{escape(tuples[i][level])}</th>")
            i = j
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return rows


_PROSE_LENGTH = 40  # characters: a text cell this long is prose, read from the left


def _align(value: Any) -> str:
    """Numbers and short labels stay right-aligned (columns of figures line up); prose does not."""
    return ' class="prose"' if isinstance(value, str) and len(value) > _PROSE_LENGTH else ""


def table_html(
    df: pd.DataFrame,
    *,
    float_format: Formatter = "{:.3g}",
    index: bool = False,
    caption: str | None = None,
    na_rep: str = UNDEFINED,
) -> str:
    """The frame as an HTML table; every label and cell is escaped.

    The table sits in a ``<div class="table-scroll">``: a table wider than the page scrolls
    sideways inside it instead of running off the page's right edge.

    Parameters
    ----------
    float_format : a ``str.format`` pattern (``"{:.1%}"``) or a function of a float.
    index : also render the index (its levels as leading header cells of each row).
    caption : plain text above the table.
    na_rep : shown for None / NaN (the project's one spelling of undefined, ``n/a``).
    """
    index_names = list(df.index.names) if index else None
    head = _header_rows(df.columns, index_names)
    body = []
    for key, row in zip(df.index, df.itertuples(index=False, name=None), strict=True):
        cells: list[str] = []
        if index:
            keys = key if isinstance(key, tuple) else (key,)
            cells.extend(f"<th>{escape(k)}</th>" for k in keys)
        cells.extend(f"<td{_align(v)}>{_cell(v, float_format, na_rep)}</td>" for v in row)
        body.append("<tr>" + "".join(cells) + "</tr>")
    cap = f"<caption>{escape(caption)}</caption>" if caption else ""
    table = f"<table>{cap}<thead>{''.join(head)}</thead><tbody>{''.join(body)}</tbody></table>"
    return f'<div class="table-scroll">{table}</div>'


def image_html(png: bytes, alt: str, caption: str | None = None) -> str:
    """A figure element holding the PNG as a ``data:image/png;base64`` URI.

    Raises
    ------
    ReportError
        ``png`` does not start with the PNG signature.
    """
    if not bytes(png[:8]) == PNG_SIGNATURE:
        raise ReportError(
            f"image {alt!r} is not a PNG (starts with {bytes(png[:8])!r}); "
            "pass the bytes of figure_to_png(fig)"
        )
    data = base64.b64encode(png).decode("ascii")
    img = f'<img src="data:image/png;base64,{data}" alt="{escape(alt)}">'
    cap = f"<figcaption>{escape(caption)}</figcaption>" if caption else ""
    return f"<figure>{img}{cap}</figure>"


def _anchor(index: int, title: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")[:40]
    return f"s{index}-{slug}" if slug else f"s{index}"


def _meta_value(value: Any) -> str:
    if isinstance(value, (Mapping, list, tuple)):
        text = json.dumps(value, indent=2, sort_keys=True, default=str)
        return (
            f"<details><summary>{len(value)} entries</summary><pre>{escape(text)}</pre></details>"
        )
    return escape(value)


def render_report(title: str, sections: Sequence[Section], *, meta: Mapping[str, Any]) -> str:
    """The complete HTML document: title, metadata, a table of contents and the sections.

    meta : shown as a list of key / value pairs; a mapping or list value as collapsible JSON.
    """
    items = "".join(f"<dt>{escape(k)}</dt><dd>{_meta_value(v)}</dd>" for k, v in meta.items())
    anchors = [_anchor(i, s.title) for i, s in enumerate(sections)]
    toc = "".join(
        f'<li><a href="#{a}">{escape(s.title)}</a></li>'
        for a, s in zip(anchors, sections, strict=True)
    )
    body = "".join(
        f'<section id="{a}"><h2>{escape(s.title)}</h2>{s.html}</section>'
        for a, s in zip(anchors, sections, strict=True)
    )
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{escape(title)}</title><style>{CSS}</style></head>"
        f'<body><header><h1>{escape(title)}</h1><dl class="meta">{items}</dl></header>'
        f"<nav><ol>{toc}</ol></nav><main>{body}</main></body></html>\n"
    )


def write_report(
    path: str | os.PathLike[str],
    title: str,
    sections: Sequence[Section],
    meta: Mapping[str, Any],
) -> Path:
    """Render the report and write it atomically, as UTF-8 (see
    :func:`grasplens._files.write_atomic`); the folder is created if needed.

    Raises
    ------
    ReportError
        The file cannot be written (the message names it).
    """
    path = Path(path)
    document = render_report(title, sections, meta=meta)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        return write_atomic(path, document)
    except OSError as exc:
        raise ReportError(f"cannot write report {str(path)!r}: {exc}") from exc
