"""The report's HTML page: one file, Plotly embedded once, the figures drawn from JSON.

Plotly's bundle (``plotly.min.js``, 4.8 MB) is embedded gzip-compressed and
base64-encoded (1.9 MB) and inflated in the browser with ``DecompressionStream``
(Chromium 80, Firefox 113, Safari 16.4): a report of a one-hour log stays under
5 MB and still needs no network. Each figure is a ``<script type="application/json">``
drawn with ``Plotly.newPlot`` once the bundle is in; the page's
``<body data-ready>`` says ``drawn`` (or ``failed``) when that is over, which is
what the PDF print and the browser test wait for.
"""

from __future__ import annotations

import base64
import functools
import gzip
import html
import json
from collections.abc import Sequence
from typing import Any

import plotly.graph_objects as go

#: The id of the script element holding the compressed Plotly bundle (the only place
#: the page's text may hold a URL: the bundle's own strings).
BUNDLE_ID = "uuvlab-plotly-bundle"
#: The id of the script element holding the manifest as JSON.
MANIFEST_ID = "uuvlab-manifest"

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1150px; color: #222; padding: 0 1em; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.6em 0; } td, th { border: 1px solid #ddd; padding: 0.25em 0.6em; }
th { background: #f4f4f4; text-align: left; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
.card { border: 1px solid #ccc; border-radius: 6px; padding: 0.6em 1em; }
.big td { font-size: 1.3em; } .caption { color: #555; font-size: 0.9em; }
.verdict { padding: 0.5em 0.8em; border-radius: 4px; font-weight: 600; }
.ok { background: #e3f4e1; } .warn { background: #fff4d6; } .bad { background: #fde2e1; }
.figure { min-height: 320px; break-inside: avoid; } pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; }
@media print { #report-status { display: none; } body { margin: 0; max-width: none; } }
"""

# Inflate the bundle, run it, then draw every figure in order; any error is said on the page.
_LOADER = """
(async () => {
  const status = document.getElementById('report-status');
  try {
    const b64 = document.getElementById('%(bundle)s').textContent.trim();
    const bin = atob(b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const inflated = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('gzip'));
    const code = await new Response(inflated).text();
    const s = document.createElement('script');
    s.textContent = code;
    document.head.appendChild(s);
    for (const el of document.querySelectorAll('script.uuvlab-figure')) {
      const spec = JSON.parse(el.textContent);
      await Plotly.newPlot(el.dataset.target, spec.data, spec.layout, {responsive: true, displaylogo: false});
    }
    status.textContent = '';
    document.body.dataset.ready = 'drawn';
  } catch (err) {
    status.textContent = 'The figures could not be drawn in this browser (' + err + ').';
    document.body.dataset.ready = 'failed';
  }
})();
"""


@functools.cache
def plotly_bundle_b64() -> str:
    """Plotly's JavaScript bundle (the one the installed plotly ships), gzip + base64.

    ``mtime=0``: the same bundle gives the same bytes, so a report is reproducible.
    """
    from plotly.offline import get_plotlyjs

    return base64.b64encode(gzip.compress(get_plotlyjs().encode(), compresslevel=9, mtime=0)).decode("ascii")


#: the characters an HTML parser acts on inside a <script> (``</script>``, ``<!--`` which puts
#: the parser in its double-escaped state until a ``-->``, entities): JSON writes them as escapes,
#: which every JSON parser reads back as the same string
_HTML_SENSITIVE = str.maketrans({"<": "\\u003c", ">": "\\u003e", "&": "\\u0026"})


def script_json(data: Any) -> str:
    """JSON safe inside ``<script type="application/json">``: ``<``, ``>`` and ``&`` written ``\\u003c`` ...

    Escaping only ``</`` was not enough: a name holding ``<!--<script>`` left the page's
    parser inside the script element, and no figure was drawn. JSON has these characters
    only inside strings, where the escape is the same character to ``JSON.parse``.
    """
    text = data if isinstance(data, str) else json.dumps(data, sort_keys=True, default=str)
    return text.translate(_HTML_SENSITIVE)


def figure_block(fig: go.Figure, index: int) -> str:
    """The div ``fig-<index>`` and the JSON it is drawn from."""
    target = f"fig-{index}"
    return (
        f'<div class="figure" id="{target}"></div>\n'
        f'<script type="application/json" class="uuvlab-figure" data-target="{target}">'
        f"{script_json(fig.to_json())}</script>"
    )


def esc(text: object) -> str:
    """``text`` escaped for HTML."""
    return html.escape(str(text), quote=True)


def table(header: Sequence[str], rows: Sequence[Sequence[object]], numeric: Sequence[int] = ()) -> str:
    """An HTML table; the columns at ``numeric`` are right-aligned."""
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td{' class=num' if i in numeric else ''}>{esc(v)}</td>" for i, v in enumerate(r)) + "</tr>"
        for r in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def page(title: str, body: str, manifest: dict[str, Any]) -> str:
    """The whole HTML document: ``body`` (already HTML), the manifest as JSON, Plotly, the loader."""
    return (
        "<!DOCTYPE html>\n<html lang='en'>\n<head>\n<meta charset='utf-8'>\n"
        f"<title>{esc(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body data-ready='no'>\n"
        f"<h1>{esc(title)}</h1>\n<p id='report-status' class='caption'>Drawing the figures...</p>\n"
        f"<noscript><p>The figures need JavaScript; the tables and the manifest do not.</p></noscript>\n{body}\n"
        f'<script type="application/json" id="{MANIFEST_ID}">{script_json(manifest)}</script>\n'
        f'<script type="application/octet-stream" id="{BUNDLE_ID}">{plotly_bundle_b64()}</script>\n'
        f"<script>{_LOADER % {'bundle': BUNDLE_ID}}</script>\n</body>\n</html>\n"
    )
