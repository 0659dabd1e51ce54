"""Self-contained interactive HTML pages (the ``[report]`` extra: plotly).

- :class:`Page`: headings, text, warnings, tables and plotly figures, written
  as one HTML file with plotly.js inlined (opens without network access).
- :func:`decimate`, :func:`minmax_indices`: min/max per bucket, so a long
  trace is drawn with a bounded number of points and no extreme hidden.
- :func:`differentiation_page`: the page of ``homodiff report`` from arrays
  (:class:`Column`, :class:`Estimate`).
- ``mpl.figure_from_matplotlib``: a matplotlib figure's lines and bars as an
  interactive plotly figure (``homodiff reproduce ... --html``).
"""

from .decimate import Decimated, decimate, minmax_indices
from .differentiation import DISPLAY_BUCKETS, Column, Estimate, differentiation_page
from .page import Page

__all__ = ["Page", "Decimated", "decimate", "minmax_indices", "Column", "Estimate",
           "differentiation_page", "DISPLAY_BUCKETS"]
