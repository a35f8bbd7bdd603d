"""Validators shared by every frozen configuration block.

Each raises ``ValueError`` whose message starts with the field's name, as the CLI prints it.
A message shows the bad value through :func:`short_repr`: at most 80 characters, however
large (or deeply shared) the value is.
"""

from __future__ import annotations

import math
import re
import reprlib

IDENTIFIER = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")
"""Names that become file names or plot labels (scenario names, vehicle ids, fleets): a
letter or digit, then up to 63 letters, digits, ``_``, ``.`` or ``-``, and no ``..``."""

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 6, 6, 6
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 60, 60, 40


def short_repr(value: object, limit: int = 80) -> str:
    """``repr(value)`` cut to ``limit`` characters, in time bounded whatever ``value`` is
    (a YAML alias bomb shares its lists: a plain ``repr`` would expand them all)."""
    try:
        text = _REPR.repr(value)
    except Exception:  # noqa: BLE001 - a hostile value's repr may fail in any way
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_of(name: str, value: object, choices: tuple[str, ...]) -> None:
    """:raises ValueError: ``value`` is not one of ``choices``, naming ``name``"""
    if value not in choices:
        raise ValueError(f"{name}: must be one of {', '.join(choices)}, got {short_repr(value)}")


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_finite(value: object) -> bool:
    # math.isfinite(10**400) raises OverflowError; every int is finite
    return _is_number(value) and (isinstance(value, int) or math.isfinite(value))


def positive(name: str, value: object) -> None:
    """``value`` is a finite number ``> 0``."""
    if not _is_finite(value) or not value > 0:
        raise ValueError(f"{name}: must be a positive finite number, got {short_repr(value)}")


def finite(name: str, value: object) -> None:
    """``value`` is a finite number."""
    if not _is_finite(value):
        raise ValueError(f"{name}: must be a finite number, got {short_repr(value)}")


def in_range(
    name: str,
    value: object,
    low: float,
    high: float,
    unit: str = "",
    *,
    open_low: bool = False,
    open_high: bool = False,
) -> None:
    """``value`` is a finite number in ``[low, high]``, the ends open when told.

    :param unit: shown after the interval, e.g. ``[m]``
    """
    ok = _is_finite(value) and (
        (low < value if open_low else low <= value)
        and (value < high if open_high else value <= high)
    )
    if not ok:
        interval = f"{'(' if open_low else '['}{low:g}, {high:g}{')' if open_high else ']'}"
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"{name}: must be a number in {interval}{suffix}, got {short_repr(value)}")


def at_most(name: str, value: object, high: float, unit: str = "") -> None:
    """``value`` (a number already checked otherwise) is ``<= high``: a plausibility bound."""
    if _is_number(value) and not value <= high:
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"{name}: must be at most {high:g}{suffix}, got {short_repr(value)}")


def integer(name: str, value: object, low: int, high: int) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is an integer (not a bool) in
    ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name}: must be an integer in [{low}, {high}], got {short_repr(value)}")


def identifier(name: str, value: object) -> None:
    """``value`` is an :data:`IDENTIFIER`: safe as a file name and as a plot label."""
    if not isinstance(value, str) or not IDENTIFIER.fullmatch(value) or ".." in value:
        raise ValueError(
            f"{name}: must be 1-64 letters, digits, '_', '.' or '-', starting with a letter "
            f"or digit, without '..', got {short_repr(value)}"
        )


def nonneg_vector(name: str, value: object, size: int) -> None:
    """``value`` is a tuple of ``size`` finite numbers ``>= 0``."""
    if (
        not isinstance(value, tuple)
        or len(value) != size
        or any(not _is_finite(v) or v < 0 for v in value)
    ):
        raise ValueError(
            f"{name}: must be {size} finite non-negative numbers, got {short_repr(value)}"
        )
