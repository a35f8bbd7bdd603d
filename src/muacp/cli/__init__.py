"""The ``muacp`` command line: parses arguments and calls the library, nothing more.

One module per family of subcommands (:mod:`muacp.cli.run`, :mod:`muacp.cli.experiment`,
:mod:`muacp.cli.bench`), the parser in :mod:`muacp.cli.parser`; this module dispatches.

Bad input (a missing file, bad YAML, a bad value) prints one line naming the field and
exits with code 2.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Sequence
from typing import Any

from muacp.cli.bench import _cmd_bench
from muacp.cli.experiment import _cmd_experiment, _cmd_perception_stats
from muacp.cli.parser import EXIT_BAD_INPUT, build_parser
from muacp.cli.run import (
    _cmd_animate,
    _cmd_export,
    _cmd_import,
    _cmd_peer,
    _cmd_report,
    _cmd_run,
    _cmd_scenarios,
)
from muacp.cli.run import _print_run as _print_run  # re-exported for callers of the old module
from muacp.errors import ScenarioError
from muacp.planning.threads import limit_blas_threads


def configure_logging(verbose: int = 0, quiet: bool = False) -> int:
    """Send the ``muacp`` loggers to stderr at the level the options ask for: warnings by
    default, info with ``-v``, debug with ``-vv``, warnings and errors only with ``--quiet``
    (whatever ``-v`` says); return it.
    A handler of an earlier call is replaced (it may write to a stream gone since)."""
    level = logging.WARNING if quiet else max(logging.DEBUG, logging.WARNING - 10 * verbose)
    logger = logging.getLogger("muacp")
    for handler in [h for h in logger.handlers if getattr(h, "muacp_cli", False)]:
        logger.removeHandler(handler)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("muacp: %(levelname)s: %(message)s"))
    handler.muacp_cli = True  # type: ignore[attr-defined]
    logger.addHandler(handler)
    logger.setLevel(level)
    return level


def _dispatch(args: argparse.Namespace) -> int:
    """Run the subcommand ``args`` names."""
    commands = {
        "export": _cmd_export,
        "import": _cmd_import,
        "experiment": _cmd_experiment,
        "bench": _cmd_bench,
        "animate": _cmd_animate,
        "report": _cmd_report,
        "perception-stats": _cmd_perception_stats,
        "peer": _cmd_peer,
    }
    if args.command == "scenarios":
        return _cmd_scenarios()
    return commands.get(args.command, _cmd_run)(args)


class _OutputFailed(Exception):
    """Standard output could not be written (a full disk or device)."""


class _Stdout:
    """``sys.stdout`` whose write errors (other than a closed pipe) are
    :class:`_OutputFailed`, told apart from every other ``OSError``."""

    def __init__(self, stream: Any) -> None:
        self._stream = stream

    def _call(self, name: str, *args: Any) -> Any:
        try:
            return getattr(self._stream, name)(*args)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise _OutputFailed(exc.strerror or str(exc)) from None

    def write(self, text: str) -> int:
        return self._call("write", text)

    def flush(self) -> None:
        self._call("flush")

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    """Point standard output at the null device: Python's flush at exit stays quiet."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``muacp`` console script."""
    args = build_parser().parse_args(argv)
    configure_logging(args.verbose, args.quiet)
    limit_blas_threads()
    stdout, sys.stdout = sys.stdout, _Stdout(sys.stdout)
    try:
        code = _dispatch(args)
        sys.stdout.flush()  # a write error of the output surfaces here, not at exit
        return code
    except (ScenarioError, FileExistsError, ValueError) as exc:
        print(f"muacp: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # SIGINT, or SIGTERM raised as Terminated
        print("muacp: interrupted", file=sys.stderr)
        return 128 + int(getattr(exc, "signum", 2))
    except BrokenPipeError:  # `muacp run ... | head`: the reader left, nothing to report
        _silence_stdout()
        return 141
    except _OutputFailed as exc:
        _silence_stdout()
        print(f"muacp: error: cannot write the output ({exc})", file=sys.stderr)
        return 1
    finally:
        sys.stdout = stdout
