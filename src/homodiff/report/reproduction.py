"""The page of ``homodiff reproduce EXPERIMENT --html``: the experiment's
figures (its matplotlib figures made interactive, :mod:`.mpl`) above its
tables and claims (the text of its ``format_text`` with real tables where
the text had aligned columns)."""

from __future__ import annotations

import re
from typing import Sequence

from .mpl import figure_from_matplotlib
from .page import Page

__all__ = ["reproduction_page"]

_TOKEN = re.compile("^\x00table (\\d+)\x00$")


def reproduction_page(title: str, intro: Sequence[str], figures: Sequence[tuple],
                      text: str, tables: Sequence[tuple]) -> Page:
    """``figures``: (file name, matplotlib Figure); ``text``: the tables'
    text, where a line ``TABLE_TOKEN`` (homodiff.reproduce.common) stands
    for ``tables[i]`` = (header, rows)."""
    page = Page(title)
    for line in intro:
        page.text(line)
    slot = page.reserve()
    page.heading("Figures")
    decimated = False
    for name, mfig in figures:
        fig, dec = figure_from_matplotlib(mfig)
        decimated |= dec
        page.heading(name, level=3)
        page.figure(fig, time_axis=False)
    page.heading("Tables")
    para: list[str] = []

    def flush():
        if para:
            page.pre("\n".join(para)) if any(p.startswith("  ") for p in para) else \
                [page.text(p) for p in para]
            para.clear()
    for line in text.splitlines():
        m = _TOKEN.match(line)
        if m:
            flush()
            header, rows = tables[int(m.group(1))]
            page.table(header, rows)
        elif line.strip():
            para.append(line)
        else:
            flush()
    flush()
    page.fill_note(slot, "Long traces are shown as the smallest and largest sample of "
                   "each of a bounded number of runs (min/max decimation), so no peak is "
                   "hidden; the tables use every sample." if decimated else
                   "Every sample of every trace is plotted.", "hd-decimation")
    page.decimated = decimated
    return page
