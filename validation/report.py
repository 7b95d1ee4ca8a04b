"""The report writer: one self-contained HTML page and a Markdown twin, plus PNG files.

A report is a list of :class:`Section`; each holds text, then figures, then tables (a section
of ``level`` 3 is a subsection of the section before it, left out of the contents). The HTML
embeds every figure as a base64 PNG (linked to its PNG file beside the page) and carries its
own CSS, so it reads offline, and folds the tables marked ``folded`` (``<details>``, the
caption as the summary); the Markdown links the PNG files written beside it and shows every
table whole. Both say the same things.
"""

from __future__ import annotations

import base64
import dataclasses
import html
from pathlib import Path

__all__ = ["Figure", "Table", "Section", "write_report"]


@dataclasses.dataclass
class Figure:
    """One chart of the report.

    Parameters
    ----------
    filename : str
        Its PNG file name, e.g. ``fig2.png``.
    png : bytes
        The PNG image.
    caption : str
        One line: what to look at.
    """
    filename: str          # PNG file name, e.g. "fig2.png"
    png: bytes
    caption: str           # one line: what to look at


@dataclasses.dataclass
class Table:
    """One table of the report.

    Parameters
    ----------
    header : list of str
        The column names.
    rows : list of list
        The cells, row by row.
    caption : str
        Its caption.
    folded : bool
        HTML: folded under its caption (Markdown: whole).
    """
    header: list
    rows: list
    caption: str = ""
    folded: bool = False   # HTML: folded under its caption (Markdown: whole)


@dataclasses.dataclass
class Section:
    """One section of the report: paragraphs, then tables, then figures.

    Parameters
    ----------
    title : str
        Its heading.
    text : list of str
        Its paragraphs (Markdown).
    tables : list of Table
        Its tables.
    figures : list of Figure
        Its charts.
    anchor : str
        Its HTML anchor (default: its number in the report).
    level : int
        2: a section (in the contents); 3: a subsection of the section before it.
    """
    title: str
    text: list = dataclasses.field(default_factory=list)      # paragraphs
    tables: list = dataclasses.field(default_factory=list)
    figures: list = dataclasses.field(default_factory=list)
    anchor: str = ""
    level: int = 2         # 2: a section (in the contents); 3: a subsection of the section before it


_CSS = """
body{font-family:-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h3{font-size:1.05em;margin-top:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0 1.2em;font-size:.85em}
th,td{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#444}.caption{font-size:.9em;color:#444;margin:.2em 0}
.ok{color:#1a7f37}.bad{color:#b3261e}code{background:#f6f6f6;padding:0 3px}
nav a{margin-right:1em}details{margin:.4em 0}summary{cursor:pointer;font-size:.95em;color:#333}
"""


def _md_cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _markdown(title, intro, sections) -> str:
    out = [f"# {title}", ""]
    out += [p + "\n" for p in intro]
    for s in sections:
        out += [f"{'#' * s.level} {s.title}", ""]
        out += [p + "\n" for p in s.text]
        for f in s.figures:
            out += [f"![{f.caption}]({f.filename})", "", f"*{f.caption}*", ""]
        for t in s.tables:
            if t.caption:
                out += [f"*{t.caption}*", ""]
            out.append("| " + " | ".join(_md_cell(h) for h in t.header) + " |")
            out.append("|" + "|".join("---" for _ in t.header) + "|")
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in t.rows]
            out.append("")
    return "\n".join(out) + "\n"


def _cell_html(c) -> str:
    text = html.escape(str(c))
    if str(c).startswith("agree"):
        return f'<td class="ok">{text}</td>'
    if str(c).startswith("differ") or str(c).startswith("FAIL"):
        return f'<td class="bad">{text}</td>'
    return f"<td>{text}</td>"


def _table_html(t) -> str:
    """A table with its caption above it, or, when ``folded``, under a ``<details>`` with the caption as summary."""
    body = ("<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in t.header) + "</tr>\n"
            + "\n".join("<tr>" + "".join(_cell_html(c) for c in row) + "</tr>" for row in t.rows) + "\n</table>")
    if t.folded:
        return f"<details><summary>{html.escape(t.caption or 'table')}</summary>\n{body}\n</details>"
    head = f'<p class="caption"><em>{html.escape(t.caption)}</em></p>\n' if t.caption else ""
    return head + body


def _html(title, intro, sections) -> str:
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>",
           f"<h1>{html.escape(title)}</h1>"]
    out += [f"<p>{html.escape(p)}</p>" for p in intro]
    out.append("<nav>" + "".join(f'<a href="#{s.anchor or i}">{html.escape(s.title)}</a>'
                                 for i, s in enumerate(sections) if s.level <= 2) + "</nav>")
    for i, s in enumerate(sections):
        out.append(f'<h{s.level} id="{s.anchor or i}">{html.escape(s.title)}</h{s.level}>')
        out += [f"<p>{html.escape(p)}</p>" for p in s.text]
        for f in s.figures:
            data = base64.b64encode(f.png).decode("ascii")
            out.append(f'<figure><a href="{html.escape(f.filename)}"><img alt="{html.escape(f.caption)}" '
                       f'src="data:image/png;base64,{data}"></a><figcaption>{html.escape(f.caption)}</figcaption>'
                       f"</figure>")
        out += [_table_html(t) for t in s.tables]
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_report(out_dir, title: str, intro: list, sections: list) -> dict:
    """Write ``report.html``, ``report.md`` and every figure's PNG into ``out_dir``.

    Returns the paths written.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The folder (made if missing).
    title : str
        The report's title.
    intro : list of str
        Its opening paragraphs.
    sections : list of Section
        Its sections, in order.

    Returns
    -------
    dict
        File name -> path written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    for s in sections:
        for f in s.figures:
            (out / f.filename).write_bytes(f.png)
            written[f.filename] = str(out / f.filename)
    (out / "report.md").write_text(_markdown(title, intro, sections), encoding="utf-8")
    (out / "report.html").write_text(_html(title, intro, sections), encoding="utf-8")
    written["report.md"] = str(out / "report.md")
    written["report.html"] = str(out / "report.html")
    return written
