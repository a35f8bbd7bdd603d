"""Code shape the project holds itself to: short functions with few parameters.

No function in ``src/`` longer than 80 lines (the CLI's argument parser excepted, a flat list
of options) and none with more than 8 parameters (``self`` and ``cls`` not counted).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "muacp"
MAX_LINES = 80
MAX_PARAMS = 8
EXEMPT = {("cli/parser.py", "build_parser")}


def _functions():
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield path.relative_to(SRC).as_posix(), node


def _params(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]
    names += [p.arg for p in (a.vararg, a.kwarg) if p is not None]
    return len([n for n in names if n not in ("self", "cls")])


def test_no_function_is_longer_than_80_lines() -> None:
    long = [
        f"{path}:{fn.lineno} {fn.name} ({fn.end_lineno - fn.lineno + 1} lines)"
        for path, fn in _functions()
        if fn.end_lineno - fn.lineno + 1 > MAX_LINES and (path, fn.name) not in EXEMPT
    ]
    assert not long, "\n".join(long)


def test_no_function_takes_more_than_8_parameters() -> None:
    wide = [
        f"{path}:{fn.lineno} {fn.name} ({_params(fn)} parameters)"
        for path, fn in _functions()
        if _params(fn) > MAX_PARAMS
    ]
    assert not wide, "\n".join(wide)


def test_the_checks_see_the_code() -> None:
    """The walk finds the planner's functions, so an empty result above means something."""
    names = {(path, fn.name) for path, fn in _functions()}
    assert ("planning/interface.py", "plan") in names
    assert len(names) > 200
