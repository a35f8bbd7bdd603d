"""Keep units in brackets literal on the documentation site.

muacp writes a value's range and unit as ``in [0.5, 30] [m]`` (docstrings) and a column as
``difference [s] [95% CI]`` (tables). Markdown reads ``[a] [b]`` as a reference link to
``b``, which MkDocs' cross-reference plugin then reports as unresolved. This file escapes
the second bracket outside code, for pages (a MkDocs hook, ``on_page_markdown``) and for
docstrings (a griffe extension, :class:`LiteralBrackets`), so the text renders as written.
"""

from __future__ import annotations

import re

from griffe import Extension, Object

_CODE = re.compile(r"(`+)(.+?)\1", re.S)
_PAIR = re.compile(r"\]( ?)\[")
_WRAPPED = re.compile(r"\](\s*\n\s*)\[")
"""A pair broken over two lines of a docstring."""


def escape_brackets(text: str) -> str:
    """``text`` with every ``] [`` (and ``][``) outside code spans and fenced blocks written
    ``] \\[``, so Markdown cannot read it as a reference link."""
    out, fenced = [], False
    for line in text.splitlines(keepends=True):
        if line.lstrip().startswith(("```", "~~~")):
            fenced = not fenced
        if fenced or line.lstrip().startswith(("```", "~~~")):
            out.append(line)
            continue
        pieces, last = [], 0
        for m in _CODE.finditer(line):
            pieces += [_PAIR.sub(r"]\1\\[", line[last : m.start()]), m.group(0)]
            last = m.end()
        pieces.append(_PAIR.sub(r"]\1\\[", line[last:]))
        out.append("".join(pieces))
    return "".join(out)


def on_page_markdown(markdown: str, **kwargs: object) -> str:
    """MkDocs hook: escape the brackets of every page."""
    return escape_brackets(markdown)


class LiteralBrackets(Extension):
    """griffe extension: escape the brackets of every docstring."""

    def on_instance(self, *, obj: Object, **kwargs: object) -> None:
        if obj.docstring is not None:
            text = escape_brackets(obj.docstring.value)
            obj.docstring.value = _WRAPPED.sub(r"]\1\\[", text)
