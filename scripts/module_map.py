#!/usr/bin/env python3
"""Who uses whom in the C core and the Python package, and what each unit
is for: the graphs behind tests/python/test_dag.py (which fails on a cycle)
and the tables of docs/maintainers.md (``make docs`` regenerates them).

    module_map.py python | c     print the Markdown table

The C graph: a unit (one .c file of c/src) uses another when it calls a
non-static function defined there (calls in comments and strings do not
count). The Python graph: a module uses another when it imports it, at any
depth of the file (an import inside a function counts). A unit's layer is
the length of the longest chain of units below it: layer 0 uses nothing of
the others, and data flows up the layers.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
C_SRC = ROOT / "c" / "src"
C_INCLUDE = ROOT / "c" / "include" / "ecompass"
PACKAGE = ROOT / "src" / "ecompass"

Graph = dict[str, set[str]]


def _strip_c(text: str) -> str:
    """C text without comments and string literals (so neither adds an edge)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


# A definition: a non-static function at the start of a line, its body
# opening after the parameter list (declarations end in ';' instead).
_C_DEFINITION = re.compile(r"^(?!static\b)[A-Za-z_][\w \t\*]*?\b(ec_\w+)\s*\([^;{]*\)\s*\{", re.M)
_C_CALL = re.compile(r"\b(ec_\w+)\s*\(")


def c_unit_graph(src: Path = C_SRC) -> Graph:
    """unit -> the other units whose functions it calls (units are .c files)."""
    texts = {p.stem: _strip_c(p.read_text()) for p in sorted(src.glob("*.c"))}
    owner = {m.group(1): unit for unit, text in texts.items() for m in _C_DEFINITION.finditer(text)}
    graph: Graph = {unit: set() for unit in texts}
    for unit, text in texts.items():
        for name in _C_CALL.findall(text):
            callee = owner.get(name)
            if callee is not None and callee != unit:
                graph[unit].add(callee)
    return graph


def _imported_modules(node: ast.AST, modules: set[str]) -> list[tuple[str, str | None]]:
    """(module of the package, name taken from it or None) of one import
    statement; anything outside the package is left out."""
    out: list[tuple[str, str | None]] = []
    if isinstance(node, ast.Import):
        for alias in node.names:
            parts = alias.name.split(".")
            if parts[0] == "ecompass" and len(parts) > 1:
                out.append((parts[1], None))
    elif isinstance(node, ast.ImportFrom):
        if node.level:
            base = (node.module or "").split(".")[0]
        elif node.module and node.module.split(".")[0] == "ecompass":
            base = node.module.split(".")[1] if "." in node.module else ""
        else:
            return out
        for alias in node.names:
            if base:
                out.append((base, alias.name))
            elif alias.name in modules:  # from ecompass import magcal
                out.append((alias.name, None))
    return [(m, name) for m, name in out if m in modules]


def python_module_graph(package: Path = PACKAGE) -> tuple[Graph, list[str]]:
    """module -> the package's modules it imports, and the private names one
    module takes from another ('module: other._name')."""
    modules = {p.stem for p in package.glob("*.py")}
    graph: Graph = {m: set() for m in modules}
    private: list[str] = []
    for path in sorted(package.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            for other, name in _imported_modules(node, modules):
                if other == path.stem:
                    continue
                graph[path.stem].add(other)
                if name and name.startswith("_") and not other.startswith("_"):
                    private.append(f"{path.stem}: {other}.{name}")
    return graph, private


def find_cycle(graph: Graph) -> list[str] | None:
    """One cycle of the graph as a path [a, b, ..., a], or None (depth-first)."""
    state: dict[str, int] = {}  # 1 on the current path, 2 done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def layers(graph: Graph) -> dict[str, int]:
    """Each node's layer: 0 without uses, else 1 + the highest layer it uses
    (the graph must have no cycle)."""
    out: dict[str, int] = {}

    def layer(node: str) -> int:
        if node not in out:
            out[node] = 1 + max((layer(n) for n in graph.get(node, ())), default=-1)
        return out[node]

    for node in graph:
        layer(node)
    return out


def _first_sentence(text: str) -> str:
    text = " ".join(text.split())
    m = re.match(r"(.+?[.:;])(\s|$)", text)
    return (m.group(1) if m else text).rstrip(":;.").replace("|", "\\|")


def _c_comment(path: Path) -> str:
    """The first sentence of a unit's leading comment or, without one, of its
    header's @brief."""
    m = re.match(r"\s*/\*+(.*?)\*/", path.read_text(), re.S)
    lead = re.sub(r"^\s*\* ?", "", m.group(1), flags=re.M).strip() if m else ""
    header = C_INCLUDE / (path.stem + ".h")
    if not lead and header.exists():
        b = re.search(r"@brief (.*?)(\n \*\s*\n|\*/)", header.read_text(), re.S)
        lead = re.sub(r"\n \* ?", " ", b.group(1)) if b else ""
    return _first_sentence(lead) if lead else "-"


def _table(rows: list[tuple[str, ...]], head: tuple[str, ...]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(" --- " for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def python_table() -> str:
    graph, _ = python_module_graph()
    lay = layers(graph)
    rows = []
    for name in sorted(graph, key=lambda n: (lay[n], n)):
        doc = ast.get_docstring(ast.parse((PACKAGE / f"{name}.py").read_text())) or "-"
        uses = ", ".join(sorted(graph[name])) or "-"
        rows.append((str(lay[name]), f"`{name}`", _first_sentence(doc), uses))
    return _table(rows, ("layer", "module", "its job", "uses"))


def c_table() -> str:
    graph = c_unit_graph()
    lay = layers(graph)
    rows = [
        (str(lay[u]), f"`{u}.c`", _c_comment(C_SRC / f"{u}.c"), ", ".join(sorted(graph[u])) or "-")
        for u in sorted(graph, key=lambda n: (lay[n], n))
    ]
    return _table(rows, ("layer", "unit", "its job", "calls"))


if __name__ == "__main__":
    kinds = {"python": python_table, "c": c_table}
    if len(sys.argv) != 2 or sys.argv[1] not in kinds:
        sys.exit("usage: module_map.py python|c")
    print(kinds[sys.argv[1]]())
