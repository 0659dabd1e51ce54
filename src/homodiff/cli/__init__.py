"""The command line ``homodiff`` (see docs/cli.md).

Subcommands: ``demo``, ``run FILE``, ``compare FILE``, ``tune FILE``,
``report FILE``, ``methods``, ``reproduce {pneumatic,craft}``. ``main(argv)`` returns the exit status:
0 success, 1 a failure that is not the input's fault, 2 bad input (one line
``homodiff: error: ...`` on stderr naming the file, line, column or
parameter, and no output file left behind), 3 the output cannot be written
(one line naming the file and the system's reason), 128 + N when stopped by
signal N (SIGINT, SIGTERM, SIGHUP; the temporary output is removed).

Layout: this module holds the command registry and ``main``; each command is
a module (``run``, ``compare``, ``demo``, ``listing``, ``reproduce``) with
``add_arguments(parser)`` and a handler ``(args) -> int``; ``_pipeline``
reads, differentiates and writes (atomic output, signals, time column);
``_config`` is the one TOML format of every command; ``_params`` the method
table. A new command is added with :func:`register_command` (or a module
listed in ``BUILTIN``).

``run`` and ``compare`` take the seeds' methods and the arbitrary-order
family (``--method taylor --order 3 --L 50``); ``--order`` is the cascade
order for the seeds' methods and the family order n for the family's. A
method parameter the chosen method does not read is refused (exit 2).
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
from typing import Callable, Sequence

from ._base import (EXIT_BAD_INPUT, EXIT_CANNOT_WRITE, EXIT_FAILURE, EXIT_OK,
                    EXIT_SIGNAL_BASE, UsageError)
from ._params import (CRAFT_DEFAULTS, DEFAULT_METHOD, GAINS, METHODS, PARAMS, MethodInfo,
                      ParamInfo, method_params)

__all__ = ["main", "build_parser", "register_command", "unregister_command", "Command",
           "METHODS", "DEFAULT_METHOD", "GAINS", "MethodInfo", "ParamInfo",
           "PARAMS", "CRAFT_DEFAULTS", "UsageError", "method_params", "EXIT_OK",
           "EXIT_FAILURE", "EXIT_BAD_INPUT", "EXIT_CANNOT_WRITE", "EXIT_SIGNAL_BASE"]


@dataclasses.dataclass(frozen=True)
class Command:
    name: str
    help: str
    add_arguments: Callable  # (argparse.ArgumentParser) -> None
    handler: Callable        # (argparse.Namespace) -> int


# Commands in the order of `homodiff --help`; modules of this package that
# define COMMAND = dict(name=, help=, add_arguments=, handler=).
BUILTIN = ("demo", "run", "compare", "tune", "report", "methods", "reproduce")
# module of each command, relative to this package (tune lives with the tuner)
_MODULES = {"methods": ".listing", "tune": "..tune.cli"}
_COMMANDS: dict[str, Command] = {}


def register_command(name: str, help: str, add_arguments: Callable, handler: Callable) -> None:
    """Add a subcommand: ``add_arguments(parser)`` declares its options and
    ``handler(args)`` runs it and returns the exit status. Raise
    :class:`UsageError` or ``homodiff.io.InputError`` for bad input (exit 2,
    one line); the output helpers of ``homodiff.cli._pipeline`` give the
    atomic output and the signal handling of ``run``."""
    _COMMANDS[name] = Command(name, help, add_arguments, handler)


def unregister_command(name: str) -> None:
    _COMMANDS.pop(name, None)


def _load_builtin():
    for name in BUILTIN:
        if name not in _COMMANDS:
            mod = importlib.import_module(_MODULES.get(name, "." + name), __name__)
            register_command(**mod.COMMAND)


def build_parser():
    from ._args import Parser
    _load_builtin()
    parser = Parser(prog="homodiff", description=(
        "Real-time numerical differentiation with discretized homogeneous "
        "differentiators (seeds: Michel, Aoustin, Barbot et al.)."))
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for cmd in _COMMANDS.values():
        cmd.add_arguments(sub.add_parser(cmd.name, help=cmd.help))
    return parser


def _error(msg: str) -> None:
    print(f"homodiff: error: {msg}", file=sys.stderr)


# The command line's own dependencies (the numerical package needs numpy
# only; scipy is for the simulators, the [sim] extra, part of [cli]): the
# distribution that provides each, and the extra to install.
_CLI_MODULES = {"pyarrow": "pyarrow", "tqdm": "tqdm", "matplotlib": "matplotlib",
                "scipy": "scipy", "plotly": "plotly"}
_EXTRA_OF = {"plotly": "report"}  # the others: cli


def _missing_extra(exc: ImportError) -> str | None:
    """The one-line message for a command whose extra is not installed."""
    name = (getattr(exc, "name", None) or "").split(".")[0]
    if name in _CLI_MODULES:
        return (f"this command needs {_CLI_MODULES[name]}, which the package does not "
                f"install by default: pip install 'homodiff[{_EXTRA_OF.get(name, 'cli')}]'")
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``homodiff``; returns the exit status."""
    try:
        from ..io import InputError, OutputError, os_reason
    except ImportError as exc:
        msg = _missing_extra(exc)
        if msg is None:
            raise
        _error(msg)
        return EXIT_FAILURE
    from ._pipeline import Interrupted, handle_signals
    try:
        with handle_signals():
            parser = build_parser()
            args = parser.parse_args(argv)
            if args.version:
                from importlib.metadata import PackageNotFoundError, version
                try:
                    print(f"homodiff {version('homodiff')}")
                except PackageNotFoundError:
                    print("homodiff (not installed)")
                return EXIT_OK
            if args.command is None:
                parser.print_help()
                return EXIT_BAD_INPUT
            return _COMMANDS[args.command].handler(args)
    except (UsageError, InputError) as exc:
        _error(str(exc))
        return EXIT_BAD_INPUT
    except OutputError as exc:
        _error(str(exc))
        return EXIT_CANNOT_WRITE
    except Interrupted as exc:
        print(f"homodiff: interrupted ({exc})", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:  # SIGINT handled by an embedding program
        print("homodiff: interrupted (SIGINT)", file=sys.stderr)
        return EXIT_SIGNAL_BASE + 2
    except BrokenPipeError:
        return EXIT_FAILURE
    except ImportError as exc:  # an extra the command needs (plotting, progress bars)
        msg = _missing_extra(exc)
        if msg is None:
            raise
        _error(msg)
        return EXIT_FAILURE
    except OSError as exc:  # not foreseen above: still one line, no traceback
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        _error(f"{where}{os_reason(exc)}")
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
