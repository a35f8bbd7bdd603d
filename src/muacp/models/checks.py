"""Validators shared by every frozen configuration block.

Each raises ``ValueError`` whose message starts with the field's name, as the CLI prints it.
"""

from __future__ import annotations

import math


def positive(name: str, value: object) -> None:
    """``value`` is a number ``> 0``."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"{name}: must be a positive number, got {value!r}")


def finite(name: str, value: object) -> None:
    """``value`` is a finite number."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name}: must be a finite number, got {value!r}")


def nonneg_vector(name: str, value: object, size: int) -> None:
    """``value`` is a tuple of ``size`` numbers ``>= 0``."""
    if (
        not isinstance(value, tuple)
        or len(value) != size
        or any(isinstance(v, bool) or not isinstance(v, int | float) or v < 0 for v in value)
    ):
        raise ValueError(f"{name}: must be {size} non-negative numbers, got {value!r}")
