"""dvsc.report.html: index and example pages with claims tables."""

from __future__ import annotations

from dvsc.report import html
from dvsc.report.html import EXAMPLE_PAGE, example_page, index_page

DOC = {
    "example": "chapter-5",
    "title": "Chapter 5 <design>",
    "dvsc_version": "0.1.0",
    "seeds": {"noise": 7},
    "figures": [{"number": "5.8", "file": "figure-5.8.png", "title": "Recovery", "notes": "rho = 1e14"}],
    "claims": [
        {"id": "a", "claim": "crossover near 1000 rad/s", "thesis": "1000", "measured": "1130",
         "verdict": "agrees", "criterion": "within 30 %", "reason": ""},
        {"id": "b", "claim": "settling 4.5 ms", "thesis": "4.5 ms", "measured": "9 ms",
         "verdict": "differs", "criterion": "within 50 %", "reason": "slower & why"},
    ],
    "results": {},
}


def test_example_page_has_every_figure_and_claim_with_verdict():
    page = example_page(DOC, summary="s")
    assert '<img src="figure-5.8.png"' in page
    assert page.count('<td class="agrees">agrees</td>') == 1
    assert page.count('<td class="differs">differs</td>') == 1
    assert "slower &amp; why" in page  # escaped
    assert "Chapter 5 &lt;design&gt;" in page
    assert 'href="results.json"' in page and "noise = 7" in page


def test_index_links_every_example_and_lists_differences():
    other = dict(DOC, example="example-3.1", title="Example 3.1", claims=DOC["claims"][:1])
    page = index_page([DOC, other])
    assert f'href="chapter-5/{EXAMPLE_PAGE}"' in page and f'href="example-3.1/{EXAMPLE_PAGE}"' in page
    assert f'chapter-5/{EXAMPLE_PAGE}#figure-5.8' in page
    assert "Where we differ" in page and "settling 4.5 ms" in page
    assert "<th>Total</th><th></th><th>3</th><th>2</th><th>1</th>" in page


def test_page_api_for_every_command_one_css():
    """H6's design / simulate / sweep pages use the same writer and stylesheet."""
    doc = html.page("dvsc design <x>", [
        html.heading("Hyperplanes"),
        html.table(["rho", "GM", "stable", "note"], [[1e14, 23.4, True, None], [2.0535e4, float("inf"), False, "a<b"]]),
        html.figure("loops.png", "Loops", notes="sigma in dB"),
        html.warnings(["zero outside the unit circle"]),
        "plain text & more",
    ], back=("../index.html", "all"))
    assert doc.count("<style>") == 1 and html.CSS in doc
    assert "<td class=\"num\">1e14</td>" in doc and "<td class=\"num\">2.05e4</td>" in doc
    assert "<td>yes</td>" in doc and "<td>no</td>" in doc and "<td>-</td>" in doc and "inf" in doc
    assert "a&lt;b" in doc and "plain text &amp; more" in doc and "dvsc design &lt;x&gt;" in doc
    assert "True" not in doc and "False" not in doc


def test_html_fragments_are_not_escaped_twice():
    p = html.paragraph(html.Html("<b>bold</b> ") + html.code("x<y"))
    assert p == "<p><b>bold</b> <code>x&lt;y</code></p>"
    assert html.warnings([]) == ""


def test_pages_are_deterministic():
    assert example_page(DOC, summary="s") == example_page(DOC, summary="s")
    assert index_page([DOC]) == index_page([DOC])
