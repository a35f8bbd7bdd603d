"""The JSON and CSV files of a run or experiment folder: JSON written with ``NaN`` and
infinities as ``null``, read back within :data:`MAX_JSON_BYTES` and :data:`MAX_JSON_DEPTH`;
CSV rows read back with their numbers converted."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

MAX_JSON_BYTES = 256 * 2**20
"""Largest JSON file of a run or experiment folder [bytes]."""


MAX_JSON_DEPTH = 64
"""Deepest nesting of JSON arrays and objects read back [-]."""


def finite_or_none(value: Any) -> Any:
    """A copy of ``value`` that strict JSON can hold: NaN and infinities become None,
    NumPy scalars and arrays plain Python values, tuples lists (mappings and lists are
    copied recursively)."""
    if isinstance(value, np.generic | np.ndarray):
        value = value.tolist()
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite_or_none(v) for v in value]
    return value


def json_text(value: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` (no ``NaN`` / ``Infinity``: written as null, see
    :func:`finite_or_none`), ending in a newline when indented."""
    text = json.dumps(finite_or_none(value), indent=indent, allow_nan=False)
    return text + "\n" if indent is not None else text


def read_csv_rows(path: Path) -> list[dict[str, str]]:
    """The rows of a CSV file with a header, as text.

    :raises ValueError: missing, unreadable, empty (no header) or ragged (a row with more
        or fewer cells than the header), naming the file and line
    """
    try:
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if not header:
                raise ValueError(f"{path}: empty (no header row)")
            rows = []
            for row in reader:
                if len(row) != len(header):
                    raise ValueError(
                        f"{path}: line {reader.line_num} has {len(row)} cells, the header "
                        f"{len(header)} (a truncated or corrupted file)"
                    )
                rows.append(dict(zip(header, row, strict=True)))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a readable CSV file ({exc})") from None
    return rows


class JSONRefused(ValueError):
    """JSON refused before parsing: too long or nested too deep."""


_JSON_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"')


def parse_json(data: bytes | str, where: str) -> Any:
    """JSON text, refused before parsing when longer than :data:`MAX_JSON_BYTES` or nested
    deeper than :data:`MAX_JSON_DEPTH`.

    :param where: the file (and line) the message names
    :raises JSONRefused: too long or too deep
    :raises ValueError: not valid JSON
    """
    raw = data.encode() if isinstance(data, str) else data
    if len(raw) > MAX_JSON_BYTES:
        raise JSONRefused(f"{where}: larger than {MAX_JSON_BYTES} bytes, the most muacp reads")
    codes = np.frombuffer(_JSON_STRING.sub(b'""', raw), dtype=np.uint8)
    depth = np.cumsum(np.isin(codes, (91, 123)).astype(np.int64) - np.isin(codes, (93, 125)))
    if depth.size and depth.max() > MAX_JSON_DEPTH:
        raise JSONRefused(f"{where}: JSON nested deeper than {MAX_JSON_DEPTH} levels")
    try:
        return json.loads(raw)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise ValueError(f"{where}: not a readable JSON file ({exc})") from None


def read_json(path: Path) -> Any:
    """A JSON file of a run folder (:func:`parse_json`'s limits).

    :raises ValueError: missing, too large, too deep or not valid JSON, naming the file
    """
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_JSON_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
    return parse_json(data, str(path))
