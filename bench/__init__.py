"""Benchmarks of homodiff (issue 6): speed of the C core and of the Python
package, peers on the same arrays, and accuracy on a seeded problem set.

Run from the repository root::

    python -m bench                  # full run -> docs/benchmarks.md, .json
    python -m bench --smoke --out D  # seconds-long check of every code path

Not part of the unit tests: CI runs the smoke version only.
"""
