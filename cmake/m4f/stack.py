#!/usr/bin/env python3
"""Worst-case stack per public entry point of the C core on Cortex-M4F,
from GCC's -fstack-usage/-fcallgraph-info=su call graph (.ci files), with the
library leaves (memcpy, ...) measured from their disassembly. Recursion,
dynamic stack and unknown callees are errors; an indirect call (the
harness's callback) or a system stub the application provides (newlib's
rand() may reach _sbrk) is reported as "+cb": the callee's stack comes on top.

    stack.py CI_DIR [--headers c/include/ecompass] [--check]

--check compares with the bounds written in the headers, a comment line
"/* Stack: <= N bytes on Cortex-M4F ... */" right before the declaration,
and fails when one is exceeded or names no function."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
BYTES = re.compile(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)")
# a bound is a line of its own right before the declaration it bounds
BOUND = re.compile(
    r"^/\* Stack: <= (\d+) bytes on Cortex-M4F[^\n]*\*/\n[\w \*]*?\b(ec_\w+)\s*\(", re.M
)
INDIRECT = "__indirect_call"
M4F_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]


class StackError(Exception):
    pass


def read_graph(ci_dir: Path) -> tuple[dict[str, int | None], dict[str, set[str]]]:
    """Frame bytes per function (None: defined elsewhere or a library) and
    the call edges, merged over every .ci file under ci_dir."""
    frames: dict[str, int | None] = {}
    edges: dict[str, set[str]] = {}
    files = sorted(ci_dir.rglob("*.ci"))
    if not files:
        raise StackError(f"no .ci files under {ci_dir} (compile with -fcallgraph-info=su)")
    for f in files:
        for line in f.read_text().splitlines():
            m = NODE.search(line)
            if m:
                title, label = m.groups()
                b = BYTES.search(label)
                if b and b.group(2) != "static":
                    raise StackError(f"{title}: {b.group(2)} stack")
                if b:
                    frames[title] = int(b.group(1))
                else:
                    frames.setdefault(title, None)
                continue
            m = EDGE.search(line)
            if m:
                edges.setdefault(m.group(1), set()).add(m.group(2))
    return frames, edges


_LIBS: list[str] = []


def _disassemble(name: str, gcc: str = "arm-none-eabi-gcc") -> list[str]:
    if not _LIBS:
        _LIBS.extend(
            subprocess.run(
                [gcc, *M4F_FLAGS, f"-print-file-name={lib}"],
                capture_output=True,
                text=True,
                check=True,
            ).stdout.strip()
            for lib in ("libc_nano.a", "libm.a")
        )
    for lib in _LIBS:
        dis = subprocess.run(
            ["arm-none-eabi-objdump", "-d", f"--disassemble={name}", lib],
            capture_output=True,
            text=True,
        ).stdout
        body = [
            line.split("\t", 2)[2].strip()
            for line in dis.splitlines()
            if re.match(r"\s+[0-9a-f]+:\t", line) and line.count("\t") >= 2
        ]
        if body:
            return body
    raise StackError(f"no code for {name} in {', '.join(_LIBS)}")


def library_frame(name: str) -> tuple[int, set[str]]:
    """Own stack of a library function (newlib-nano for this core) from its
    code: pushes, vpushes and sp subtractions; and the functions it calls."""
    total, calls = 0, set()
    for text in _disassemble(name):
        m = re.match(r"bl\s+[0-9a-f]+\s+<([\w.]+)>", text)
        if m:
            calls.add(m.group(1))
        if re.match(r"blx\s+r", text):
            calls.add(INDIRECT)
        m = re.match(r"(push|stmdb\s+sp!,|vpush)(?:\.w)?\s+\{([^}]*)\}", text)
        if m:
            for part in m.group(2).split(","):
                part = part.strip()
                r = re.match(r"([rsd])(\d+)-[rsd](\d+)", part)
                size = 8 if part.startswith("d") else 4
                total += (int(r.group(3)) - int(r.group(2)) + 1) * size if r else size
        m = re.match(r"sub(?:\.w|w)?\s+sp,\s*(?:sp,\s*)?#(\d+)", text)
        if m:
            total += int(m.group(1))
    return total, calls


def worst(frames, edges, leaves: dict[str, tuple[int, set[str]]]):
    """worst(f) -> (bytes, path, has_indirect) by depth-first search."""
    memo: dict[str, tuple[int, list[str], bool]] = {}

    def visit(f: str, stack: list[str]):
        if f in memo:
            return memo[f]
        if f in stack:
            raise StackError("recursion: " + " -> ".join(stack + [f]))
        own = frames.get(f)
        callees = edges.get(f, set())
        if own is None:  # not compiled here: a newlib function
            name = f.split(":")[-1]
            if name not in leaves:
                try:
                    leaves[name] = library_frame(name)
                except StackError:  # a system stub (_exit, _sbrk): the application's
                    leaves[name] = (0, {INDIRECT})
            own, callees = leaves[name]
        best, path, ind = 0, [], False
        for g in sorted(callees):
            if g == INDIRECT:
                ind = True
                continue
            b, p, i = visit(g, stack + [f])
            ind |= i
            if b > best:
                best, path = b, p
        memo[f] = (own + best, [f.split(":")[-1]] + path, ind)
        return memo[f]

    return visit


def header_bounds(headers: Path) -> tuple[set[str], dict[str, int]]:
    """The functions the headers declare, and the bounds their doc comments give."""
    declared, out = set(), {}
    for h in sorted(headers.glob("*.h")):
        text = h.read_text()
        declared |= set(re.findall(r"^[\w][\w \*]*?\b(ec_[a-z]\w*)\s*\(", text, re.M))
        for m in BOUND.finditer(text):
            out[m.group(2)] = int(m.group(1))
    return declared, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ci_dir", type=Path)
    ap.add_argument(
        "--headers",
        type=Path,
        default=Path(__file__).resolve().parents[2] / "c" / "include" / "ecompass",
    )
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    try:
        frames, edges = read_graph(args.ci_dir)
        visit = worst(frames, edges, {})
        declared, bounds = header_bounds(args.headers)
        public = sorted(f for f in declared if frames.get(f) is not None)
        fails = []
        print(f"{'entry point':32} {'stack B':>8} {'bound B':>8}  deepest path")
        for f in public:
            b, path, ind = visit(f, [])
            bound = bounds.get(f)
            flag = ""
            if bound is not None and b > bound:
                flag = "  EXCEEDS"
                fails.append(f"{f}: {b} B > bound {bound} B")
            print(
                f"{f:32} {b:>8}{'+cb' if ind else '   '}{bound if bound is not None else '-':>6}  "
                f"{' > '.join(path)}{flag}"
            )
        for f in sorted(set(bounds) - set(public)):
            fails.append(f"{f}: bound in a header but no such function")
    except StackError as exc:
        print(f"stack.py: {exc}", file=sys.stderr)
        return 2
    if args.check:
        if not bounds:
            fails.append(f"no 'Stack: <= N bytes on Cortex-M4F' bounds in {args.headers}")
        for f in fails:
            print(f"FAIL: {f}")
        if fails:
            return 1
        print(f"stack bounds: {len(bounds)} entry points within their header bounds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
