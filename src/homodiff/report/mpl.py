"""A matplotlib figure as an interactive plotly figure: its lines (with
their colours, widths, dashes and labels), bar charts, titles, axis labels,
log scales and y limits, one subplot per axes (in the figure's grid), lines
decimated for display (min/max per bucket). Used for the reproduction
pages, so the figures are drawn once (matplotlib) and shown both as PNG and
as an interactive page.
"""

from __future__ import annotations

import numpy as np

from .decimate import decimate
from .differentiation import DISPLAY_BUCKETS

__all__ = ["figure_from_matplotlib"]

_DASHES = {"--": "dash", ":": "dot", "-.": "dashdot"}


def _color(c) -> str:
    from matplotlib.colors import to_hex
    return to_hex(c)


def _grid(axes):
    """(rows, cols, {axes: (row, col)}) from the axes' subplot specs."""
    pos = {}
    for ax in axes:
        spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
        if spec is None:
            pos[ax] = (len(pos), 0)
            continue
        pos[ax] = (spec.rowspan.start, spec.colspan.start)
    rows = 1 + max(r for r, _ in pos.values())
    cols = 1 + max(c for _, c in pos.values())
    return rows, cols, pos


def figure_from_matplotlib(mfig, *, buckets: int = DISPLAY_BUCKETS, title: str = ""):
    """(plotly Figure, decimated: bool) of a matplotlib Figure."""
    import plotly.graph_objects as go
    from matplotlib.container import BarContainer
    from matplotlib.lines import Line2D
    from plotly.subplots import make_subplots

    axes = [a for a in mfig.get_axes() if a.get_visible()]
    rows, cols, pos = _grid(axes)
    titles = [""] * (rows * cols)
    for ax, (r, c) in pos.items():
        titles[r * cols + c] = ax.get_title()
    shared = len(axes) > 1 and all(set(ax.get_shared_x_axes().get_siblings(ax)) == set(axes)
                                   for ax in axes)
    fig = make_subplots(rows=rows, cols=cols, subplot_titles=titles, shared_xaxes=shared,
                        vertical_spacing=0.12 if not shared else 0.06, horizontal_spacing=0.08)
    decimated = False
    seen = set()
    for ax, (r, c) in pos.items():
        row, col = r + 1, c + 1
        bar_patches = set()
        for cont in ax.containers:
            if isinstance(cont, BarContainer):
                ticks = [t.get_text() for t in ax.get_xticklabels()]
                locs = list(ax.get_xticks())
                x, y = [], []
                for p in cont.patches:
                    bar_patches.add(p)
                    xc = p.get_x() + p.get_width() / 2
                    k = int(np.argmin([abs(xc - l) for l in locs])) if locs else -1
                    x.append(ticks[k] if 0 <= k < len(ticks) and ticks[k] else xc)
                    y.append(p.get_height())
                label = cont.get_label() or ""
                show = bool(label) and not label.startswith("_") and label not in seen
                seen.add(label)
                fig.add_trace(go.Bar(x=x, y=y, name=label, showlegend=show, legendgroup=label,
                                     marker_color=_color(cont.patches[0].get_facecolor())
                                     if cont.patches else None), row=row, col=col)
        for ln in ax.get_lines():
            if not isinstance(ln, Line2D) or not ln.get_visible():
                continue
            x = np.asarray(ln.get_xdata(), dtype=np.float64)
            y = np.asarray(ln.get_ydata(), dtype=np.float64)
            if x.size == 0:
                continue
            label = ln.get_label() or ""
            show = bool(label) and not label.startswith("_")
            trans = ln.get_transform()
            if trans != ax.transData:  # axhline / axvline: span the data range
                if np.allclose(x, x[0]) and not np.allclose(y, y[0]):
                    lo, hi = ax.get_ylim()
                    fig.add_vline(x=float(x[0]), line_dash=_DASHES.get(ln.get_linestyle()),
                                  line_color=_color(ln.get_color()), line_width=0.8,
                                  row=row, col=col)
                    continue
                if np.allclose(y, y[0]):
                    fig.add_hline(y=float(y[0]), line_dash=_DASHES.get(ln.get_linestyle()),
                                  line_color=_color(ln.get_color()), line_width=0.8,
                                  row=row, col=col)
                    continue
            d = decimate(x, y, buckets)
            decimated |= d.decimated
            key = (label, _color(ln.get_color()))
            fig.add_trace(go.Scatter(x=d.x, y=d.y.astype(np.float32), mode="lines",
                                     name=label if show else "",
                                     showlegend=show and key not in seen,
                                     legendgroup=label if show else None,
                                     line=dict(color=_color(ln.get_color()),
                                               width=max(0.5, 1.4 * ln.get_linewidth()),
                                               dash=_DASHES.get(ln.get_linestyle()))),
                          row=row, col=col)
            if show:
                seen.add(key)
        fig.update_xaxes(title_text=ax.get_xlabel() or None, row=row, col=col)
        fig.update_yaxes(title_text=ax.get_ylabel() or None, row=row, col=col)
        if ax.get_yscale() == "log":
            lo, hi = ax.get_ylim()
            fig.update_yaxes(type="log", row=row, col=col,
                             range=[np.log10(lo), np.log10(hi)] if lo > 0 else None)
        elif not ax.get_autoscaley_on():
            fig.update_yaxes(range=list(ax.get_ylim()), row=row, col=col)
        if not ax.get_autoscalex_on() and ax.get_xscale() == "linear" and not ax.containers:
            fig.update_xaxes(range=list(ax.get_xlim()), row=row, col=col)
    h, w = mfig.get_size_inches()[::-1]
    fig.update_layout(template="plotly_white", height=int(max(320, 95 * h)),
                      margin=dict(l=60, r=20, t=60, b=50), title=title or None,
                      barmode="group")
    return fig, decimated
