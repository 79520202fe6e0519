"""HTML pages for ``dvsc reproduce``: an index and one page per example.

Pages are static, self-contained (inline CSS, relative links to the PNGs
beside them) and deterministic: the same results give byte-identical pages
(no timestamps). They take the JSON documents written to ``results.json``
(see :meth:`dvsc.reproduce.core.ExampleReport.to_dict`), so a page can also
be rebuilt from files alone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from html import escape
from typing import Any

__all__ = ["example_page", "index_page", "claims_table", "EXAMPLE_PAGE"]

#: File name of the per-example page inside ``DIR/<example>/``.
EXAMPLE_PAGE = "report.html"

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 1.5em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; width: 100%; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 4px 6px; vertical-align: top; text-align: left; }
th { background: #f3f3f3; }
td.agrees { background: #e5f5e5; color: #145214; font-weight: 600; }
td.differs { background: #fbe4e4; color: #8a1010; font-weight: 600; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
code { background: #f6f6f6; padding: 0 3px; }
.small { font-size: 0.85em; color: #555; }
"""


def _page(title: str, body: str) -> str:
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
    )


def claims_table(claims: Sequence[Mapping[str, Any]]) -> str:
    """The claims table: claim, thesis value, measured, verdict, criterion and reason."""
    rows = [
        "<table>\n<tr><th>#</th><th>Claim</th><th>Thesis</th><th>Measured</th>"
        "<th>Verdict</th><th>Criterion</th><th>Reason / note</th></tr>"
    ]
    for i, c in enumerate(claims, 1):
        v = c["verdict"]
        rows.append(
            f"<tr id=\"{escape(c['id'])}\"><td>{i}</td><td>{escape(c['claim'])}</td>"
            f"<td>{escape(c['thesis'])}</td><td>{escape(c['measured'])}</td>"
            f"<td class=\"{escape(v)}\">{escape(v)}</td><td>{escape(c['criterion'])}</td>"
            f"<td>{escape(c.get('reason', ''))}</td></tr>"
        )
    rows.append("</table>")
    return "\n".join(rows)


def _verdict_counts(claims: Sequence[Mapping[str, Any]]) -> tuple[int, int]:
    agree = sum(1 for c in claims if c["verdict"] == "agrees")
    return agree, len(claims) - agree


def example_page(doc: Mapping[str, Any], *, summary: str = "") -> str:
    """The page for one example from its ``results.json`` document."""
    title = doc["title"]
    claims = doc["claims"]
    agree, differ = _verdict_counts(claims)
    parts = [
        "<p class=\"small\"><a href=\"../index.html\">&larr; all examples</a></p>",
        f"<h1>{escape(title)}</h1>",
    ]
    if summary:
        parts.append(f"<p>{escape(summary)}</p>")
    parts.append(
        f"<p>{len(claims)} claims checked: <b>{agree} agree</b>, <b>{differ} differ</b>. "
        "Numbers are in <a href=\"results.json\"><code>results.json</code></a>"
        f" (dvsc {escape(str(doc.get('dvsc_version', '')))}).</p>"
    )
    seeds = doc.get("seeds") or {}
    if seeds:
        parts.append(
            "<p class=\"small\">Random seeds: "
            + ", ".join(f"<code>{escape(str(k))} = {escape(str(v))}</code>" for k, v in seeds.items())
            + "</p>"
        )
    parts.append("<h2>Claims</h2>")
    parts.append(claims_table(claims))
    parts.append("<h2>Figures</h2>")
    for f in doc["figures"]:
        parts.append(
            f"<figure id=\"figure-{escape(f['number'])}\"><img src=\"{escape(f['file'])}\" "
            f"alt=\"Figure {escape(f['number'])}\">"
            f"<figcaption><b>Figure {escape(f['number'])}:</b> {escape(f['title'])}"
            + (f"<br><span class=\"small\">{escape(f['notes'])}</span>" if f.get("notes") else "")
            + "</figcaption></figure>"
        )
    return _page(title, "\n".join(parts))


def index_page(docs: Sequence[Mapping[str, Any]]) -> str:
    """The index linking every example page, with its verdict counts."""
    parts = [
        "<h1>dvsc: thesis reproduction</h1>",
        "<p>R. T. Lyle, <i>Hyperplane design for discrete variable structure control with loop "
        "transfer recovery</i>, M.S. thesis, Oklahoma State University, 2000. Each example page "
        "shows the thesis's figures recomputed by dvsc and a table of the thesis's claims beside "
        "the numbers we measured.</p>",
        "<table>\n<tr><th>Example</th><th>Figures</th><th>Claims</th><th>Agree</th><th>Differ</th></tr>",
    ]
    total_a = total_d = 0
    for d in docs:
        a, n = _verdict_counts(d["claims"])
        total_a += a
        total_d += n
        figs = ", ".join(
            f"<a href=\"{escape(d['example'])}/{EXAMPLE_PAGE}#figure-{escape(f['number'])}\">{escape(f['number'])}</a>"
            for f in d["figures"]
        )
        parts.append(
            f"<tr><td><a href=\"{escape(d['example'])}/{EXAMPLE_PAGE}\">{escape(d['title'])}</a></td>"
            f"<td>{figs}</td><td>{len(d['claims'])}</td><td>{a}</td><td>{n}</td></tr>"
        )
    parts.append(f"<tr><th>Total</th><th></th><th>{total_a + total_d}</th><th>{total_a}</th><th>{total_d}</th></tr>")
    parts.append("</table>")
    differs = [(d, c) for d in docs for c in d["claims"] if c["verdict"] == "differs"]
    if differs:
        parts.append("<h2>Where we differ from the thesis</h2><ul>")
        for d, c in differs:
            parts.append(
                f"<li><a href=\"{escape(d['example'])}/{EXAMPLE_PAGE}#{escape(c['id'])}\">{escape(d['example'])}</a>: "
                f"{escape(c['claim'])} (thesis: {escape(c['thesis'])}; measured: {escape(c['measured'])}). "
                f"{escape(c.get('reason', ''))}</li>"
            )
        parts.append("</ul>")
    return _page("dvsc: thesis reproduction", "\n".join(parts))
