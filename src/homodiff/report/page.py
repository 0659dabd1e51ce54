"""One self-contained HTML page of interactive plots and tables.

Why Plotly: its Python package (``pip install 'homodiff[report]'``) ships
the whole plotly.js bundle, so the page inlines it and opens without any
network access; zoom, pan, hover and linked axes work without a server (a
Bokeh page needs its BokehJS inlined too, but linking plots of different
documents and the min/max decimation would be ours either way); and its
figures are plain JSON, with numpy arrays written as base64 typed arrays
(8 or 4 bytes a value instead of ~18 digits), which keeps a page of many
traces small.

A :class:`Page` is a list of blocks (headings, text, notes, warnings,
tables, figures). Figures whose x axis is time are linked: zooming one
zooms every other time figure of the page to the same span (rows of one
figure share their x axis already).
"""

from __future__ import annotations

import html
import json
import math
import os
from typing import Iterable, Sequence

__all__ = ["Page", "fmt_cell"]

_STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;
max-width:1400px;padding:0 1.5em 3em;color:#222;background:#fff}
h1{font-size:1.5em;margin:1em 0 .3em}h2{font-size:1.2em;margin:1.6em 0 .4em;
border-bottom:1px solid #ddd;padding-bottom:.2em}h3{font-size:1.05em;margin:1.2em 0 .3em}
p{margin:.3em 0}.hd-note{color:#555;font-size:.92em}
.hd-warn{background:#fff4e5;border-left:4px solid #e08a00;padding:.4em .8em;margin:.4em 0}
.hd-ok{background:#eef8ee;border-left:4px solid #3a3;padding:.4em .8em;margin:.4em 0}
table{border-collapse:collapse;margin:.5em 0 1em;font-size:.88em}
th,td{border:1px solid #ddd;padding:.25em .6em;text-align:right;white-space:nowrap}
th{background:#f4f4f4}.hd-wrap td,.hd-wrap th{white-space:normal;text-align:left;max-width:60em}td:first-child,th:first-child{text-align:left}
caption{caption-side:top;text-align:left;font-weight:600;padding:.3em 0}
.hd-figure{width:100%;margin:.5em 0}pre{background:#f7f7f7;padding:.6em;overflow-x:auto}
"""

# Renders every figure, then links the x ranges of the time figures. Sets
# body[data-rendered] to the number of figures drawn (what a test waits for).
_SCRIPT = """
(function(){
  var divs=[].slice.call(document.querySelectorAll('div.hd-figure'));
  // The x range of a relayout event on any row (xaxis, xaxis2, ...): the
  // rows of one figure match, so one key says it; null if x did not change.
  function xrange(ev){
    for(var k in ev){
      var m=/^(xaxis\\d*)\\.(range|autorange)/.exec(k);
      if(!m)continue;
      if(m[2]==='autorange'){if(ev[k]===true)return {'xaxis.autorange':true};continue;}
      var r=ev[m[1]+'.range'];
      if(r)return {'xaxis.range':[r[0],r[1]]};
      var r0=ev[m[1]+'.range[0]'],r1=ev[m[1]+'.range[1]'];
      if(r0!==undefined&&r1!==undefined)return {'xaxis.range':[r0,r1]};
    }
    return null;
  }
  // A span passed on to figure d is expected back as d's own relayout event
  // (its echo), which is not passed on again: no loop, and an echo that
  // comes late (a slow machine) cannot undo a newer zoom.
  function link(src){
    src.on('plotly_relayout',function(ev){
      if(src.dataset.link!=='time')return;
      var upd=xrange(ev);
      if(!upd)return;
      var key=JSON.stringify(upd);
      if(src.hdExpect===key){src.hdExpect=null;return;}
      divs.forEach(function(d){
        if(d===src||d.dataset.link!=='time')return;
        // every x axis of d (its rows match, but a range given to one row
        // alone may be overridden by another row's autorange)
        var send={};
        Object.keys(d.layout).filter(function(k){return /^xaxis\\d*$/.test(k);})
          .forEach(function(k){
            if(upd['xaxis.autorange'])send[k+'.autorange']=true;
            else{send[k+'.range']=upd['xaxis.range'].slice();send[k+'.autorange']=false;}
          });
        d.hdExpect=key;
        Plotly.relayout(d,send);
      });
    });
  }
  var drawn=divs.map(function(div){
    var spec=JSON.parse(document.getElementById(div.id+'-data').textContent);
    return Plotly.newPlot(div,spec.data,spec.layout,
      {responsive:true,displaylogo:false,scrollZoom:false});
  });
  // Once all are drawn the page has its final width (scroll bar): resize
  // every figure to it, then link them and say the page is ready.
  Promise.all(drawn).then(function(){
    return Promise.all(divs.map(function(d){return Plotly.Plots.resize(d);}));
  }).then(function(){
    divs.forEach(link);
    document.body.dataset.rendered=String(divs.length);
  },function(e){console.error('homodiff report: a figure failed to draw: '+e);});
})();
"""


def fmt_cell(v) -> str:
    """A table cell: 4 significant digits for floats, '-' for None/NaN."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "-" if math.isnan(v) else str(v)
        return f"{v:.4g}"
    return str(v)


class Page:
    """Blocks of an HTML page, written by :meth:`write` as one file."""

    def __init__(self, title: str):
        self.title = title
        self._blocks: list[str] = []
        self._figures = 0
        self.decimated = False  # set by builders that decimated a trace for display

    @property
    def figures(self) -> int:
        """Number of figures on the page."""
        return self._figures

    def heading(self, text: str, level: int = 2) -> None:
        self._blocks.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def text(self, text: str) -> None:
        self._blocks.append(f"<p>{html.escape(text)}</p>")

    def note(self, text: str) -> None:
        self._blocks.append(f'<p class="hd-note">{html.escape(text)}</p>')

    def warning(self, text: str) -> None:
        self._blocks.append(f'<p class="hd-warn">{html.escape(text)}</p>')

    def reserve(self) -> int:
        """An empty block to fill later (:meth:`fill_note`): for a note above
        the figures that is known only once they are built."""
        self._blocks.append("")
        return len(self._blocks) - 1

    def fill_note(self, slot: int, text: str, element_id: str = "") -> None:
        ident = f' id="{html.escape(element_id)}"' if element_id else ""
        self._blocks[slot] = f'<p class="hd-note"{ident}>{html.escape(text)}</p>'

    def ok(self, text: str) -> None:
        self._blocks.append(f'<p class="hd-ok">{html.escape(text)}</p>')

    def pre(self, text: str) -> None:
        self._blocks.append(f"<pre>{html.escape(text)}</pre>")

    def table(self, header: Sequence[str], rows: Iterable[Sequence], caption: str = "",
              *, wrap: bool = False) -> None:
        """A table; ``wrap``: long cells wrap (else each stays on one line)."""
        head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(fmt_cell(c))}</td>" for c in r)
                       + "</tr>" for r in rows)
        cap = f"<caption>{html.escape(caption)}</caption>" if caption else ""
        cls = "hd-table hd-wrap" if wrap else "hd-table"
        self._blocks.append(f'<table class="{cls}">{cap}<thead><tr>{head}</tr></thead>'
                            f"<tbody>{body}</tbody></table>")

    def figure(self, fig, *, time_axis: bool = False, height: int | None = None) -> str:
        """Add a plotly Figure; ``time_axis``: its x axis is time, linked
        with the page's other time figures. Returns the figure's element id."""
        self._figures += 1
        fid = f"hd-fig-{self._figures}"
        if height is not None:
            fig.update_layout(height=height)
        spec = json.loads(fig.to_json())
        data = json.dumps({"data": spec.get("data", []), "layout": spec.get("layout", {})},
                          separators=(",", ":"))
        data = data.replace("</", "<\\/")  # never closes the script element
        link = ' data-link="time"' if time_axis else ""
        ntr = len(spec.get("data", []))
        self._blocks.append(f'<div id="{fid}" class="hd-figure"{link} data-traces="{ntr}">'
                            f'</div><script type="application/json" id="{fid}-data">'
                            f"{data}</script>")
        return fid

    def to_html(self) -> str:
        from plotly.offline import get_plotlyjs
        js = get_plotlyjs()
        return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<meta name=\"viewport\" content=\"width=device-width\">"
                f"<title>{html.escape(self.title)}</title><style>{_STYLE}</style>"
                f"<script>{js}</script></head><body>\n<h1>{html.escape(self.title)}</h1>\n"
                + "\n".join(self._blocks)
                + f"\n<script>{_SCRIPT}</script>\n</body></html>\n")

    def write(self, path) -> int:
        """Write the page to ``path`` atomically (a temporary file renamed
        over it; nothing is left behind on failure). Returns its size in bytes."""
        from ..io import OutputError, atomic_path
        text = self.to_html()
        with atomic_path(path) as tmp:
            try:
                with open(tmp, "w", encoding="utf-8") as f:
                    f.write(text)
            except OSError as exc:
                raise OutputError.from_os(os.fspath(path), exc) from None
        return os.path.getsize(path)
