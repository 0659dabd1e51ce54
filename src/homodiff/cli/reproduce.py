"""``homodiff reproduce {pneumatic,craft}``: hands over to homodiff.reproduce."""

from __future__ import annotations

import importlib
import json
import sys

import numpy as np

from ._args import Parser
from ._base import EXIT_FAILURE, EXIT_OK, UsageError

EXPERIMENTS = (("pneumatic", "[P] Tables I-II and figures, pneumatic actuator"),
               ("craft", "[S] noise table, [M] Figs. 4-7, CRAFT robot"))


def add_arguments(p):
    rsub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", parser_class=Parser,
                            required=True)
    for exp, what in EXPERIMENTS:
        e = rsub.add_parser(exp, help=what)
        mod = _reproduce_module(exp)
        if mod is not None and hasattr(mod, "add_arguments"):
            mod.add_arguments(e)
            e.add_argument("--html", action="store_true",
                           help=f"also write the figures and tables as one interactive, "
                                f"self-contained page, OUT/{exp}.html (needs the [report] "
                                "extra)")
        else:
            e.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
            e.add_argument("--out", "-o", metavar="DIR", default=f"reproduce-{exp}",
                           help="output folder")
            e.add_argument("--json", action="store_true", help="print the result as JSON")
            e.add_argument("--short", action="store_true", help="a short run (seconds)")


def _reproduce_module(exp: str):
    """homodiff.reproduce.<exp>, or None if this installation lacks it."""
    name = f"homodiff.reproduce.{exp}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == name or name.startswith(exc.name + ".")):
            return None
        raise


def cmd_reproduce(args) -> int:
    mod = _reproduce_module(args.experiment)
    if mod is None:
        print(f"homodiff: error: reproduce {args.experiment}: not available in this "
              f"installation (module homodiff.reproduce.{args.experiment} is missing)",
              file=sys.stderr)
        return EXIT_FAILURE
    try:  # the modules validate their options with ValueError naming them
        if getattr(args, "html", False):
            return _with_html(mod, args)
        if hasattr(mod, "main"):
            return int(mod.main(args) or 0)
        result = mod.run(seed=args.seed, out=args.out, short=args.short,
                         progress=sys.stderr.isatty())
    except ValueError as exc:
        raise UsageError(f"reproduce {args.experiment}: {exc}") from None
    print(json.dumps(result, indent=2, default=_json_default) if args.json else result)
    return EXIT_OK


def _with_html(mod, args) -> int:
    """Run the experiment, print its tables as usual, and write OUT/<exp>.html."""
    import os
    from ..report.reproduction import reproduction_page
    from ..reproduce import common as C
    import plotly  # noqa: F401  (the [report] extra, checked before the long run)
    with C.capture_figures() as figures:
        res = mod.run(seed=args.seed, out=args.out, short=args.short,
                      progress=sys.stderr.isatty())
    print(json.dumps(res, indent=2) if args.json else mod.format_text(res))
    with C.capture_tables() as tables:
        text = mod.format_text(res)
    doc = (mod.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ").replace("``", "")
    page = reproduction_page(
        f"homodiff reproduce {args.experiment}",
        [doc, f"seed {res.get('seed')}{', short run' if res.get('short') else ''}; "
              f"computed in {res.get('seconds', float('nan')):.1f} s"],
        figures, text, tables)
    path = os.path.join(args.out, f"{args.experiment}.html")
    size = page.write(path)
    if not args.json:
        print(f"wrote {path} ({size / 1e6:.2f} MB, {page.figures} figures)")
    return EXIT_OK


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)



COMMAND = dict(name="reproduce", help="reproduce a seed's experiment on the simulated "
               "test bench ([P] pneumatic actuator, [S]/[M] CRAFT)",
               add_arguments=add_arguments, handler=cmd_reproduce)
