"""Splitting a line of text into fields: the one tokenizer of the project's
CSV files (csvio) and of the log reader (logs). Delimiters comma, semicolon,
tab or runs of blanks; RFC 4180 quoting (a quoted field may hold the
delimiter, '#' and doubled quotes, not a line end); '#' comments outside
quotes."""

from __future__ import annotations

import re

from ecompass.errors import InputError

#: A quoted field (RFC 4180: a quote inside it is doubled).
_QUOTED = r'"((?:[^"]|"")*)"'
#: One field and what ends it, per delimiter (None: runs of blanks): blanks
#: around a field are trimmed (as unquoted fields are), so the blanks exclude
#: the delimiter.
_FIELD: dict[str | None, re.Pattern[str]] = {
    d: re.compile(rf"[{blanks}]*(?:{_QUOTED}[{blanks}]*|([^\"{re.escape(d)}]*))({re.escape(d)}|$)")
    for d, blanks in ((",", " \t"), (";", " \t"), ("\t", " "))
}
_FIELD[None] = re.compile(rf'(?:{_QUOTED}|([^\s"]+))(\s+|$)')


def split_fields(line: str, delimiter: str | None, source: str = "", number: int = 0) -> list[str]:
    """The fields of a line, trimmed; RFC 4180 quoting is read (a quoted
    field may hold the delimiter, '#' and doubled quotes). ``source`` and
    ``number`` name the line in the message of a malformed quote."""
    if '"' in line:
        return _split_quoted(line, delimiter, f"{source}: line {number}")
    if delimiter is None:
        return line.split()
    return [f.strip() for f in line.split(delimiter)]


def _split_quoted(line: str, delimiter: str | None, where: str) -> list[str]:
    pattern = _FIELD[delimiter]
    text = line.strip() if delimiter is None else line
    out: list[str] = []
    pos = 0
    while True:
        m = pattern.match(text, pos)
        if m is None:
            what = (
                "a quote is not closed (a quoted field spanning lines is not read)"
                if text.count('"') % 2
                else "a quote inside an unquoted field, or text after a closing quote"
            )
            raise InputError(f"{where}: {what}")
        quoted, plain, end = m.group(1), m.group(2), m.group(3)
        out.append(quoted.replace('""', '"') if quoted is not None else plain.strip())
        if not end:
            return out
        pos = m.end()


def unquoted(line: str) -> str:
    """The line without its quoted fields (where a delimiter or '#' counts)."""
    return re.sub(_QUOTED, "", line) if '"' in line else line


def strip_comment(line: str) -> str:
    """The line up to its first '#' outside quotes (the rest is a comment)."""
    cut = line.find("#")
    if cut < 0:
        return line
    if '"' in line:
        for m in re.finditer("#", line):
            if line.count('"', 0, m.start()) % 2 == 0:
                return line[: m.start()]
        return line
    return line[:cut]


def detect_delimiter(line: str) -> str | None:
    """The first of ';', tab and ',' outside quotes, or None (runs of blanks)."""
    line = unquoted(line)
    for d in (";", "\t", ","):
        if d in line:
            return d
    return None
