"""Text from users (scenario, file, column and port names, commands) made
safe to print on a terminal: every table and message goes through
:func:`printable`.

A name is data, and a terminal obeys control characters: ESC starts
sequences that clear the screen, retitle the window or rewrite what was
printed before; CR and LF split one message into several; bidirectional
overrides reorder what is shown. Each such character is printed as a
Python-style escape instead, so the line shows what the name holds.
"""

from __future__ import annotations

import unicodedata

#: Shown by name, as Python writes them.
_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
#: Unicode categories escaped: controls (C0, DEL, C1), format characters
#: (bidirectional overrides, zero-width ones), line and paragraph separators,
#: surrogates (which cannot be written as UTF-8) and unassigned code points.
_ESCAPED_CATEGORIES = {"Cc", "Cf", "Zl", "Zp", "Cs", "Cn"}


def _escape(c: str) -> str:
    if c in _NAMED:
        return _NAMED[c]
    code = ord(c)
    return (
        f"\\x{code:02x}"
        if code < 0x100
        else f"\\u{code:04x}"
        if code < 0x10000
        else f"\\U{code:08x}"
    )


def printable(text: str) -> str:
    """``text`` with every control, format or separator character escaped
    (ESC as \\x1b, LF as \\n, U+202E as \\u202e); printable text unchanged."""
    text = str(text)
    if text.isprintable():  # the common case, and fast (the space counts as printable)
        return text
    return "".join(
        _escape(c) if unicodedata.category(c) in _ESCAPED_CATEGORIES else c for c in text
    )


def printable_lines(text: str) -> str:
    """:func:`printable` of each line, the line ends kept (a report of
    several lines that quotes names)."""
    return "\n".join(printable(line) for line in str(text).split("\n"))
