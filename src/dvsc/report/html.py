"""The one HTML writer of dvsc: static, self-contained, deterministic pages.

Every page any command writes (``dvsc reproduce``'s index and example pages,
``dvsc design / simulate / sweep`` pages) is built from the pieces here and
shares one stylesheet, :data:`CSS`. Pages have no timestamps, so the same
results give byte-identical pages; images are linked relatively.

Building blocks (each returns an :class:`Html` fragment, a ``str`` that is
already safe to insert):

* :func:`page` - a whole document from a title and fragments;
* :func:`heading`, :func:`paragraph`, :func:`link`, :func:`code`;
* :func:`table` - cells formatted for people (:func:`cell`: ``1e14``,
  ``yes``/``no``, ``-`` for None) and escaped;
* :func:`figure` - an image with caption and notes;
* :func:`claims_table` - a thesis claim beside what was measured, with its
  verdict;
* :func:`warnings` / :func:`warning` - a list of warnings (or nothing) / one warning.

Text passed as ``str`` is always escaped; pass an :class:`Html` fragment to
insert markup. :func:`example_page` and :func:`index_page` are the
``dvsc reproduce`` pages, built from the ``results.json`` documents alone.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from html import escape
from typing import Any

import numpy as np

from .._format import num

__all__ = [
    "CSS",
    "Html",
    "cell",
    "page",
    "heading",
    "paragraph",
    "link",
    "code",
    "table",
    "figure",
    "claims_table",
    "warnings",
    "warning",
    "example_page",
    "index_page",
    "EXAMPLE_PAGE",
]

#: File name of the per-example page inside ``DIR/<example>/``.
EXAMPLE_PAGE = "report.html"

#: The one stylesheet of every dvsc page.
CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 1.5em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; width: 100%; font-size: 0.9em; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 4px 6px; vertical-align: top; text-align: left; }
th { background: #f3f3f3; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.agrees { background: #e5f5e5; color: #145214; font-weight: 600; }
td.differs { background: #fbe4e4; color: #8a1010; font-weight: 600; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
code { background: #f6f6f6; padding: 0 3px; }
.small { font-size: 0.85em; color: #555; }
ul.warnings { border-left: 4px solid #c77d00; background: #fff6e5; padding: 0.5em 0.5em 0.5em 2em; }
ul.warnings li { color: #6b4400; }
"""


class Html(str):
    """A fragment of HTML that is inserted as is (text in a plain ``str`` is escaped).

    Examples
    --------
    >>> Html("<b>x</b>") + " & y"
    '<b>x</b> &amp; y'
    >>> isinstance(paragraph("a < b"), Html)
    True
    """

    __slots__ = ()

    def __add__(self, other: str) -> "Html":
        return Html(str.__add__(self, _text(other)))

    def __radd__(self, other: str) -> "Html":
        return Html(_text(other) + str(self))


def _text(x: Any) -> str:
    return x if isinstance(x, Html) else escape(str(x))


def cell(x: Any) -> Html:
    """One value as table-cell text a person reads: numbers by :func:`dvsc._format.num`.

    Parameters
    ----------
    x
        A str (escaped), :class:`Html` (kept), bool (``yes``/``no``), None
        (``-``), an int, a float (``1e14``; ``did not settle``-style text is
        the caller's), a complex number, or a sequence of them (comma joined).

    Returns
    -------
    Html

    Examples
    --------
    >>> cell(1e14), cell(True), cell(None), cell(0.5 - 0.25j), cell([1, 2.5])
    ('1e14', 'yes', '-', '0.5 - 0.25j', '1, 2.5')
    >>> cell("a & b")
    'a &amp; b'
    """
    if isinstance(x, Html):
        return x
    if isinstance(x, str):
        return Html(escape(x))
    if x is None:
        return Html("-")
    if isinstance(x, (bool, np.bool_)):
        return Html("yes" if x else "no")
    if isinstance(x, (int, np.integer)):
        return Html(str(int(x)))
    if isinstance(x, (float, np.floating)):
        return Html(num(x))
    if isinstance(x, (complex, np.complexfloating)):
        re, im = float(np.real(x)), float(np.imag(x))
        if im == 0 or not math.isfinite(im):
            return Html(num(re))
        return Html(f"{num(re)} {'-' if im < 0 else '+'} {num(abs(im))}j")
    if isinstance(x, (list, tuple, np.ndarray)):
        return Html(", ".join(cell(v) for v in np.asarray(x, dtype=object).ravel()))
    return Html(escape(str(x)))


def page(title: str, parts: Iterable[str], *, back: tuple[str, str] | None = None) -> str:
    """A whole HTML document with the shared stylesheet.

    Parameters
    ----------
    title
        Document title and first heading.
    parts
        Fragments in order (a plain ``str`` part is escaped as a paragraph).
    back
        ``(href, text)`` of a link shown above the heading, e.g. to an index.

    Returns
    -------
    str
        The document, ending in a newline.

    Examples
    --------
    >>> doc = page("Design <x>", [paragraph("ok")], back=("../index.html", "all examples"))
    >>> doc.startswith("<!DOCTYPE html>"), "<h1>Design &lt;x&gt;</h1>" in doc
    (True, True)
    """
    body = []
    if back is not None:
        body.append(f'<p class="small"><a href="{escape(back[0])}">&larr; {escape(back[1])}</a></p>')
    body.append(f"<h1>{escape(title)}</h1>")
    body.extend(p if isinstance(p, Html) else paragraph(p) for p in parts)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{escape(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
        + "\n".join(body) + "\n</body>\n</html>\n"
    )


def heading(text: str, level: int = 2, *, id: str | None = None) -> Html:
    """A section heading ``<h2>`` (``level`` 2-4).

    Parameters
    ----------
    text
        Heading text (escaped).
    level
        2, 3 or 4.
    id
        Optional anchor.

    Returns
    -------
    Html

    Examples
    --------
    >>> heading("Claims", id="claims")
    '<h2 id="claims">Claims</h2>'
    """
    level = min(max(int(level), 2), 4)
    anchor = f' id="{escape(id)}"' if id else ""
    return Html(f"<h{level}{anchor}>{_text(text)}</h{level}>")


def paragraph(text: str, *, cls: str | None = None) -> Html:
    """A paragraph (text escaped unless it is :class:`Html`).

    Parameters
    ----------
    text
        The text.
    cls
        Optional CSS class (``"small"``).

    Returns
    -------
    Html

    Examples
    --------
    >>> paragraph("rho < 1e14", cls="small")
    '<p class="small">rho &lt; 1e14</p>'
    """
    c = f' class="{escape(cls)}"' if cls else ""
    return Html(f"<p{c}>{_text(text)}</p>")


def link(href: str, text: str) -> Html:
    """A relative link.

    Parameters
    ----------
    href
        Target (escaped).
    text
        Link text (escaped unless :class:`Html`).

    Returns
    -------
    Html

    Examples
    --------
    >>> link("design.json", "design.json")
    '<a href="design.json">design.json</a>'
    """
    return Html(f'<a href="{escape(href)}">{_text(text)}</a>')


def code(text: str) -> Html:
    """Inline code.

    Parameters
    ----------
    text
        The code text (escaped).

    Returns
    -------
    Html

    Examples
    --------
    >>> code("results.json")
    '<code>results.json</code>'
    """
    return Html(f"<code>{escape(str(text))}</code>")


def table(
    header: Sequence[Any],
    rows: Iterable[Sequence[Any]],
    *,
    row_ids: Sequence[str] | None = None,
    cell_classes: Sequence[Sequence[str | None]] | None = None,
    caption: str | None = None,
) -> Html:
    """A table; every cell through :func:`cell`, numbers right-aligned.

    Parameters
    ----------
    header
        Column headings.
    rows
        Rows of values (see :func:`cell`).
    row_ids
        Optional anchor per row.
    cell_classes
        Optional CSS class per cell (same shape as ``rows``).
    caption
        Optional caption.

    Returns
    -------
    Html

    Examples
    --------
    >>> t = table(["rho", "stable"], [[1e14, True]])
    >>> "<td class=\\"num\\">1e14</td><td>yes</td>" in t
    True
    """
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{_text(caption)}</caption>")
    out.append("<tr>" + "".join(f"<th>{_text(h)}</th>" for h in header) + "</tr>")
    for i, row in enumerate(rows):
        rid = f' id="{escape(row_ids[i])}"' if row_ids is not None else ""
        cells = []
        for j, v in enumerate(row):
            cls = cell_classes[i][j] if cell_classes is not None else None
            if cls is None and isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool):
                cls = "num"
            c = f' class="{escape(cls)}"' if cls else ""
            cells.append(f"<td{c}>{cell(v)}</td>")
        out.append(f"<tr{rid}>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return Html("\n".join(out))


def figure(src: str, caption: str, *, notes: str = "", id: str | None = None, alt: str | None = None) -> Html:
    """An image with its caption (and small-print notes).

    Parameters
    ----------
    src
        Relative image path.
    caption
        Caption text (escaped unless :class:`Html`).
    notes
        Optional second caption line.
    id
        Optional anchor.
    alt
        Alternative text (defaults to the caption).

    Returns
    -------
    Html

    Examples
    --------
    >>> figure("loops.png", "Target and compensator loops")[:40]
    '<figure><img src="loops.png" alt="Target'
    """
    anchor = f' id="{escape(id)}"' if id else ""
    extra = f'<br><span class="small">{_text(notes)}</span>' if notes else ""
    return Html(f'<figure{anchor}><img src="{escape(src)}" alt="{escape(alt or str(caption))}">'
                f"<figcaption>{_text(caption)}{extra}</figcaption></figure>")


def warnings(messages: Iterable[str]) -> Html:
    """The warnings as a highlighted list; an empty fragment when there are none.

    Parameters
    ----------
    messages
        One line each.

    Returns
    -------
    Html

    Examples
    --------
    >>> warnings([])
    ''
    >>> warnings(["zero outside the unit circle at -3.03"])
    '<ul class="warnings"><li>Warning: zero outside the unit circle at -3.03</li></ul>'
    """
    items = [f"<li>Warning: {_text(m)}</li>" for m in messages]
    return Html(f'<ul class="warnings">{"".join(items)}</ul>' if items else "")


def warning(text: str) -> Html:
    """One warning line (same style as :func:`warnings`).

    Parameters
    ----------
    text
        The warning (escaped unless :class:`Html`).

    Returns
    -------
    Html

    Examples
    --------
    >>> warning("no rho reaches -20 dB")
    '<ul class="warnings"><li>Warning: no rho reaches -20 dB</li></ul>'
    """
    return warnings([text])


def claims_table(claims: Sequence[Mapping[str, Any]]) -> Html:
    """The claims table: claim, thesis value, measured, verdict, criterion and reason.

    Parameters
    ----------
    claims
        Dicts with ``id``, ``claim``, ``thesis``, ``measured``, ``verdict``
        (``"agrees"`` / ``"differs"``), ``criterion`` and ``reason``; each
        row is anchored by its ``id``.

    Returns
    -------
    Html

    Examples
    --------
    >>> c = {"id": "x.y", "claim": "crossover near 1000 rad/s", "thesis": "1000", "measured": "1.22e3 rad/s",
    ...      "verdict": "agrees", "criterion": "within 30 %", "reason": ""}
    >>> '<td class="agrees">agrees</td>' in claims_table([c])
    True
    """
    rows, classes, ids = [], [], []
    for i, c in enumerate(claims, 1):
        v = c["verdict"]
        rows.append([i, c["claim"], c["thesis"], c["measured"], v, c["criterion"], c.get("reason", "")])
        classes.append([None, None, None, None, v, None, None])
        ids.append(c["id"])
    return table(["#", "Claim", "Thesis", "Measured", "Verdict", "Criterion", "Reason / note"], rows,
                 row_ids=ids, cell_classes=classes)


def _verdict_counts(claims: Sequence[Mapping[str, Any]]) -> tuple[int, int]:
    agree = sum(1 for c in claims if c["verdict"] == "agrees")
    return agree, len(claims) - agree


def example_page(doc: Mapping[str, Any], *, summary: str = "") -> str:
    """The ``dvsc reproduce`` page of one example, from its ``results.json`` document.

    Parameters
    ----------
    doc
        The document (``title``, ``claims``, ``figures``, ``seeds``, ``dvsc_version``).
    summary
        A paragraph describing the example.

    Returns
    -------
    str

    Examples
    --------
    >>> doc = {"title": "T", "claims": [], "figures": [{"number": "5.8", "file": "figure-5.8.png",
    ...        "title": "Recovery", "notes": ""}], "seeds": {}, "dvsc_version": "0"}
    >>> '<img src="figure-5.8.png"' in example_page(doc)
    True
    """
    claims = doc["claims"]
    agree, differ = _verdict_counts(claims)
    parts: list[str] = []
    if summary:
        parts.append(paragraph(summary))
    parts.append(paragraph(Html(
        f"{len(claims)} claims checked: <b>{agree} agree</b>, <b>{differ} differ</b>. Numbers are in "
        f"{link('results.json', code('results.json'))} (dvsc {escape(str(doc.get('dvsc_version', '')))}).")))
    seeds = doc.get("seeds") or {}
    if seeds:
        parts.append(paragraph(Html("Random seeds: " + ", ".join(code(f"{k} = {v}") for k, v in seeds.items())),
                               cls="small"))
    parts.append(heading("Claims"))
    parts.append(claims_table(claims))
    parts.append(heading("Figures"))
    for f in doc["figures"]:
        parts.append(figure(f["file"], Html(f"<b>Figure {escape(f['number'])}:</b> {escape(f['title'])}"),
                            notes=f.get("notes", ""), id=f"figure-{f['number']}", alt=f"Figure {f['number']}"))
    return page(doc["title"], parts, back=("../index.html", "all examples"))


def index_page(docs: Sequence[Mapping[str, Any]]) -> str:
    """The index of ``dvsc reproduce``: every example present, with its verdict counts.

    Parameters
    ----------
    docs
        The ``results.json`` documents of the examples present, in order.

    Returns
    -------
    str

    Examples
    --------
    >>> d = {"example": "section-2.1", "title": "S", "figures": [], "claims": [{"verdict": "agrees"}]}
    >>> "<th>Total</th><th></th><th>1</th><th>1</th><th>0</th>" in index_page([d])
    True
    """
    parts: list[str] = [paragraph(Html(
        "R. T. Lyle, <i>Hyperplane design for discrete variable structure control with loop transfer "
        "recovery</i>, M.S. thesis, Oklahoma State University, 2000. Each example page shows the thesis's "
        "figures recomputed by dvsc and a table of the thesis's claims beside the numbers we measured."))]
    rows = ["<table>", "<tr><th>Example</th><th>Figures</th><th>Claims</th><th>Agree</th><th>Differ</th></tr>"]
    total_a = total_d = 0
    for d in docs:
        a, n = _verdict_counts(d["claims"])
        total_a, total_d = total_a + a, total_d + n
        key = d["example"]
        figs = ", ".join(link(f"{key}/{EXAMPLE_PAGE}#figure-{f['number']}", f["number"]) for f in d["figures"])
        rows.append(f"<tr><td>{link(f'{key}/{EXAMPLE_PAGE}', d['title'])}</td><td>{figs}</td>"
                    f'<td class="num">{len(d["claims"])}</td><td class="num">{a}</td><td class="num">{n}</td></tr>')
    rows.append(f"<tr><th>Total</th><th></th><th>{total_a + total_d}</th><th>{total_a}</th><th>{total_d}</th></tr>")
    rows.append("</table>")
    parts.append(Html("\n".join(rows)))
    differs = [(d, c) for d in docs for c in d["claims"] if c["verdict"] == "differs"]
    if differs:
        parts.append(heading("Where we differ from the thesis"))
        items = [f"<li>{link(d['example'] + '/' + EXAMPLE_PAGE + '#' + c['id'], d['example'])}: "
                 f"{escape(c['claim'])} (thesis: {escape(c['thesis'])}; measured: {escape(c['measured'])}). "
                 f"{escape(c.get('reason', ''))}</li>" for d, c in differs]
        parts.append(Html("<ul>" + "\n".join(items) + "</ul>"))
    return page("dvsc: thesis reproduction", parts)
