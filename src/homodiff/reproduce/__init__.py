"""Reproduction of the seeds' experiments on the simulated benches.

- ``homodiff.reproduce.pneumatic``: [P] Tables I-II, Figs. 3-7, 9.
- ``homodiff.reproduce.craft``: [S] Table of sigma, [M] Figs. 4-7.

Each module has ``run(*, seed=0, out=DIR, short=False, progress=True) ->
dict`` (the tables, JSON-serialisable; PNG figures and table files written
in ``out``), ``format_text(result) -> str``, and ``add_arguments(parser)``
/ ``main(args)`` for the command line.
"""

__all__ = ["pneumatic", "craft"]
