"""The generator behind the runnable examples of README.md and docs/*.md.

Each example is a cog block (cogapp): the commands or code sit in an HTML
comment, which does not render, and cog writes the fenced block below it from
a real run. ``make docs`` regenerates every block in place; the check in the
tests (tests/python/test_docs.py) regenerates into a copy and compares it with
the committed text by :func:`compare`.

Every block of one document runs in that document's own scratch directory,
in document order, so a file one example makes is there for the next one;
``tests``, ``c`` and ``cmake`` in it link to the source tree's. Commands
run under bash with the interpreter's own bin directory (the .venv's
``ecompass``) first on PATH, a fixed locale and no terminal.

The helpers, called from a block as ``docgen.NAME(...)``:

- ``sh(commands)``: run each command (lines joined at a trailing backslash;
  ``#`` lines are comments) and show them as a ``sh`` block, no output.
- ``run(commands, keep=...)``: run each command and show ``$ command`` and
  what it printed (stdout and stderr, in order) as a ``text`` block; ``keep``
  (regular expressions) keeps the matching lines and folds each run of the
  others into one ``...``; a pattern that matches no line is an error.
- ``output(command)``: run a command and return what it printed, for a
  block that builds a table from it.
- ``table(command, same=...)``: run a command that prints Markdown (a table)
  and write that as the block's text; ``same`` names what the numbers are
  exact for (a compiler version), and another one keeps the committed text.
- ``python(code, check=...)``: execute the code in the document's namespace
  (its working directory the scratch directory) and show it as a ``python``
  block; ``check``, not shown, asserts what the code's comments claim.
- ``file(name, text, lang)``: write a file into the scratch directory and
  show its text as a block of that language.
- ``c(code, prelude=...)``: compile and link the C code against the core
  (its ``#include`` lines at file scope, the rest as the body of ``main``;
  ``prelude``, not shown, declares what the reader's firmware would have,
  such as a sensor driver) and show it as a ``c`` block; ``run=True`` also
  runs it.

``requires`` (on ``sh`` and ``run``) names programs a block needs beyond
Python (``qemu-system-arm``): where one is missing the block keeps its
committed text and a warning says so, so the check runs on any machine
and ``make docs`` there leaves those blocks as they were.

With DOCGEN_TIMES set, each command's wall time goes to stderr.

A command whose exit status is not in ``status`` (default 0) stops the
generation with its output, so a stale or broken example fails ``make docs``
and the check alike.
"""

from __future__ import annotations

import atexit
import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: One command's bound: the slowest example (validate --target m4f) takes
#: about 15 s unloaded; this holds at a load of 6 with a wide margin.
TIMEOUT_S = 600

_workdirs: dict[str, Path] = {}
_namespaces: dict[str, dict] = {}


class _Cog:
    """cog's module, which exists only while cog runs (the check imports
    this file for compare() alone)."""

    def __getattr__(self, name):
        import cog as module

        return getattr(module, name)


cog = _Cog()


class ExampleFailed(RuntimeError):
    """An example did not run as its block says."""


def _key() -> str:
    return Path(cog.inFile).name


def workdir() -> Path:
    """The current document's scratch directory (made on first use)."""
    key = _key()
    if key not in _workdirs:
        d = Path(tempfile.mkdtemp(prefix=f"ecompass-docs-{Path(key).stem}-"))
        for name in ("tests", "c", "cmake"):  # what examples name in the source tree
            (d / name).symlink_to(ROOT / name, target_is_directory=True)
        _workdirs[key] = d
    return _workdirs[key]


def cleanup() -> None:
    """Remove every scratch directory (the check calls this when done)."""
    for d in _workdirs.values():
        shutil.rmtree(d, ignore_errors=True)
    _workdirs.clear()
    _namespaces.clear()


atexit.register(cleanup)


def _env() -> dict:
    keep = {
        k: v
        for k, v in os.environ.items()
        if k in ("HOME", "TMPDIR", "USER") or k.startswith("ECOMPASS_C_BUILD")
    }
    bindir = str(Path(sys.executable).parent)
    keep.update(
        PATH=bindir + os.pathsep + os.environ.get("PATH", "/usr/bin:/bin"),
        LC_ALL="C.UTF-8",
        PYTHONUNBUFFERED="1",
        COLUMNS="200",
        TERM="dumb",
        ECOMPASS_SOURCE_DIR=str(ROOT),
    )
    return keep


def _commands(text: str) -> list[tuple[str, str]]:
    """The commands of a block as (as written, as run): continuation lines
    joined for the run, kept for the reader; comment lines skipped."""
    out, shown, cur = [], [], ""
    for line in textwrap.dedent(text).strip("\n").splitlines():
        if not cur and (not line.strip() or line.lstrip().startswith("#")):
            continue
        shown.append(line)
        if line.rstrip().endswith("\\"):
            cur += line.rstrip()[:-1] + " "
            continue
        out.append(("\n".join(shown), cur + line))
        shown, cur = [], ""
    if cur:
        out.append(("\n".join(shown), cur))
    return out


def _exec(cmd: str, status) -> str:
    allowed = {status} if isinstance(status, int) else set(status)
    start_s = time.monotonic()
    try:
        proc = subprocess.run(
            ["bash", "-c", cmd],
            cwd=workdir(),
            env=_env(),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=TIMEOUT_S,
        )
    except subprocess.TimeoutExpired:
        raise ExampleFailed(f"{cog.inFile}: '{cmd}' ran over {TIMEOUT_S} s") from None
    if os.environ.get("DOCGEN_TIMES"):
        print(f"docgen: {time.monotonic() - start_s:6.2f} s  {cmd[:100]}", file=sys.stderr)
    if proc.returncode not in allowed:
        raise ExampleFailed(
            f"{cog.inFile}: '{cmd}' exited {proc.returncode} "
            f"(expected {sorted(allowed)}):\n{proc.stdout}"
        )
    return proc.stdout


def _fence(lang: str, body: str) -> None:
    cog.outl(f"```{lang}")
    cog.out(body.rstrip("\n") + "\n")
    cog.outl("```")


def _fold(lines: list[str], keep) -> list[str]:
    pats = [re.compile(p) for p in keep]
    out: list[str] = []
    for line in lines:
        if any(p.search(line) for p in pats):
            out.append(line)
        elif not out or out[-1] != "...":
            out.append("...")
    return out


def _missing(requires) -> bool:
    """Keep the block's committed text when a program it needs is absent."""
    absent = [p for p in requires if shutil.which(p) is None]
    if absent:
        print(
            f"docgen: {cog.inFile}: {', '.join(absent)} not found: block kept as committed",
            file=sys.stderr,
        )
        cog.out(cog.previous)
    return bool(absent)


def sh(commands: str, status=0, requires=()) -> None:
    """Run the commands; show them (no output) as a sh block."""
    if _missing(requires):
        return
    for _, cmd in _commands(commands):
        _exec(cmd, status)
    _fence("sh", textwrap.dedent(commands).strip("\n"))


def run(commands: str, keep=None, status=0, requires=()) -> None:
    """Run the commands; show each and its output as a text block."""
    if _missing(requires):
        return
    shown: list[str] = []
    printed: list[str] = []
    for written, cmd in _commands(commands):
        lines = _exec(cmd, status).rstrip("\n").splitlines()
        printed += lines
        if keep is not None:
            lines = _fold(lines, keep)
        shown += [f"$ {written}", *lines]
    # a pattern that keeps nothing means the output changed under the example
    unused = [p for p in keep or () if not any(re.search(p, line) for line in printed)]
    if unused:
        raise ExampleFailed(
            f"{cog.inFile}: keep pattern {unused[0]!r} matches no line of:\n" + "\n".join(printed)
        )
    _fence("text", "\n".join(shown))


def output(cmd: str, status=0) -> str:
    """Run one command and return what it printed, for a block that builds
    its text (a table) from a run."""
    return _exec(cmd, status)


def table(cmd: str, requires=(), same: str | None = None) -> None:
    """Run one command and write what it printed (Markdown: a table and its
    lines) as the block's text, unfenced. ``same``: a regular expression for
    what the output is exact for (a compiler's version line); where its match
    in the committed text differs from the new one, the committed text is
    kept and a warning says so, as for a missing program."""
    if _missing(requires):
        return
    text = _exec(cmd, 0)
    if same is not None:
        old, new = re.search(same, cog.previous), re.search(same, text)
        if new is None:
            raise ExampleFailed(f"{cog.inFile}: {same!r} matches nothing '{cmd}' printed:\n{text}")
        if old is not None and old.group(0) != new.group(0):
            print(
                f"docgen: {cog.inFile}: the committed text is for {old.group(0)!r}, this "
                f"machine has {new.group(0)!r}: block kept as committed",
                file=sys.stderr,
            )
            cog.out(cog.previous)
            return
    cog.out(text.rstrip("\n") + "\n")


def python(code: str, check: str = "") -> None:
    """Execute the code in the document's namespace, then ``check`` (not
    shown: assertions that hold what the code's comments say); show the code."""
    code = textwrap.dedent(code).strip("\n")
    ns = _namespaces.setdefault(_key(), {"__name__": "__docs__"})
    here = os.getcwd()
    os.chdir(workdir())
    try:
        exec(compile(code, f"<{cog.inFile} example>", "exec"), ns)
        exec(compile(textwrap.dedent(check), f"<{cog.inFile} example's check>", "exec"), ns)
    finally:
        os.chdir(here)
    _fence("python", code)


def file(name: str, text: str, lang: str = "", mode: int = 0o644) -> None:
    """Write a file into the scratch directory; show its text."""
    text = textwrap.dedent(text).strip("\n") + "\n"
    path = workdir() / name
    path.write_text(text)
    path.chmod(mode)
    _fence(lang, text)


def c(code: str, prelude: str = "", run: bool = False) -> None:
    """Compile (and with run=True run) the C example against the core."""
    code = textwrap.dedent(code).strip("\n")
    lines = code.splitlines()
    includes = [ln for ln in lines if ln.startswith("#include")]
    body = [ln for ln in lines if not ln.startswith("#include")]
    src = "\n".join(
        [
            "#include <stdint.h>",
            *includes,
            textwrap.dedent(prelude),
            "int main(void) {",
            *body,
            "return 0;",
            "}",
            "",
        ]
    )
    d = workdir() / "c-example"
    d.mkdir(exist_ok=True)
    (d / "example.c").write_text(src)
    # the host build's library where the tests name it (make test builds it
    # first), else the core's sources
    build = os.environ.get("ECOMPASS_C_BUILD")
    lib = (ROOT / build / "libecompass.a") if build else None
    sources = (
        str(lib)
        if lib is not None and lib.is_file()
        else " ".join(str(p) for p in sorted((ROOT / "c" / "src").glob("*.c")))
    )
    cc = os.environ.get("CC", "cc")
    _exec(
        f"cd c-example && {cc} -std=c99 -Wall -Werror -Wno-unused-variable "
        f"-I{ROOT / 'c' / 'include'} example.c {sources} -lm -o example"
        + (" && ./example" if run else ""),
        0,
    )
    _fence("c", code)


# -- the check ---------------------------------------------------------------

#: Numbers in generated text: a sign, digits, a fraction, an exponent.
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
#: Numbers with a fraction or an exponent agree when |a - b| <= ABS_TOL +
#: REL_TOL * max(|a|, |b|): the CLI prints 3 significant figures (a last
#: digit is up to 1 % of the value), and the noise-free figures are float32
#: rounding, below 1e-4 deg, whose digits vary by compiler and NumPy.
REL_TOL = 0.02
ABS_TOL = 1e-4


def _tokens(text: str):
    """(kind, value) tokens: words exact, whitespace collapsed, numbers."""
    toks = []
    for line_no, line in enumerate(text.splitlines(), 1):
        pos = 0
        for m in _NUMBER.finditer(line):
            # a number glued to a word (md5, x86, ec_online_update, 6-axis) is part of the word
            if m.start() > 0 and (line[m.start() - 1].isalnum() or line[m.start() - 1] == "_"):
                continue
            toks += [("w", w, line_no) for w in line[pos : m.start()].split()]
            toks.append(("n", m.group(), line_no))
            pos = m.end()
        toks += [("w", w, line_no) for w in line[pos:].split()]
    return toks


def _same_number(a: str, b: str) -> bool:
    if a == b:
        return True
    if re.fullmatch(r"[-+]?\d+", a) and re.fullmatch(r"[-+]?\d+", b):
        return False  # counts, seeds, sizes: exact
    x, y = float(a), float(b)
    return abs(x - y) <= ABS_TOL + REL_TOL * max(abs(x), abs(y))


def compare(committed: str, generated: str) -> list[str]:
    """The differences that matter between two texts: every word exact
    (whitespace aside), every number within the tolerance above."""
    a, b = _tokens(committed), _tokens(generated)
    problems = []
    # the texts may differ in length: the first token past the shorter is reported below
    for (ka, va, la), (kb, vb, lb) in zip(a, b, strict=False):
        if ka != kb or (ka == "w" and va != vb) or (ka == "n" and not _same_number(va, vb)):
            problems.append(f"line {la}: committed {va!r}, generated {vb!r} (line {lb})")
            if len(problems) >= 10:
                break
    if not problems and len(a) != len(b):
        longer, name = (a, "committed") if len(a) > len(b) else (b, "generated")
        extra = longer[min(len(a), len(b))]
        problems.append(f"the {name} text goes on at line {extra[2]}: {extra[1]!r}")
    return problems
