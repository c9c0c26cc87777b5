"""The units of the C core and the modules of the package call each other in
one direction: the graph of who uses whom has no cycle. A cycle means a
maintainer cannot read, test or move one unit without the other; the layer
order is written in c/src/magcal_internal.h and docs/maintainers.md."""
from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Dict, List, Optional, Set, Tuple

ROOT = Path(__file__).resolve().parents[2]
C_SRC = ROOT / "c" / "src"
PACKAGE = ROOT / "src" / "ecompass"


def _strip_c(text: str) -> str:
    """C text without comments and string literals (so neither adds an edge)."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    text = re.sub(r"//[^\n]*", " ", text)
    return re.sub(r'"(?:\\.|[^"\\])*"', '""', text)


# A definition: a non-static function at the start of a line, its body
# opening after the parameter list (declarations end in ';' instead).
_C_DEFINITION = re.compile(r"^(?!static\b)[A-Za-z_][\w \t\*]*?\b(ec_\w+)\s*\([^;{]*\)\s*\{", re.M)
_C_CALL = re.compile(r"\b(ec_\w+)\s*\(")


def c_unit_graph(src: Path = C_SRC) -> Dict[str, Set[str]]:
    """unit -> the other units whose functions it calls (units are .c files)."""
    texts = {p.stem: _strip_c(p.read_text()) for p in sorted(src.glob("*.c"))}
    owner = {m.group(1): unit for unit, text in texts.items() for m in _C_DEFINITION.finditer(text)}
    graph: Dict[str, Set[str]] = {unit: set() for unit in texts}
    for unit, text in texts.items():
        for name in _C_CALL.findall(text):
            callee = owner.get(name)
            if callee is not None and callee != unit:
                graph[unit].add(callee)
    return graph


def _imported_modules(node: ast.AST, modules: Set[str]) -> List[Tuple[str, Optional[str]]]:
    """(module of the package, name taken from it or None) of one import
    statement; anything outside the package is left out."""
    out: List[Tuple[str, Optional[str]]] = []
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


def python_module_graph(package: Path = PACKAGE) -> Tuple[Dict[str, Set[str]], List[str]]:
    """module -> the package's modules it imports (at any depth of the file,
    so an import inside a function counts), and the private names one
    module takes from another ('module: other._name')."""
    modules = {p.stem for p in package.glob("*.py")}
    graph: Dict[str, Set[str]] = {m: set() for m in modules}
    private: List[str] = []
    for path in sorted(package.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            for other, name in _imported_modules(node, modules):
                if other == path.stem:
                    continue
                graph[path.stem].add(other)
                if name and name.startswith("_") and not other.startswith("_"):
                    private.append(f"{path.stem}: {other}.{name}")
    return graph, private


def find_cycle(graph: Dict[str, Set[str]]) -> Optional[List[str]]:
    """One cycle of the graph as a path [a, b, ..., a], or None (depth-first)."""
    state: Dict[str, int] = {}  # 1 on the current path, 2 done
    path: List[str] = []

    def visit(node: str) -> Optional[List[str]]:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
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


def test_the_cycle_finder_finds_a_cycle_and_passes_a_dag():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_c_graph_sees_a_call_into_another_unit(tmp_path):
    (tmp_path / "low.c").write_text("int ec_low(void)\n{\n    return 1; /* ec_high() */\n}\n")
    (tmp_path / "high.c").write_text('int ec_high(void)\n{\n    return ec_low() + 1;\n}\n'
                                     'static int ec_local(void) { return ec_high(); }\n')
    assert c_unit_graph(tmp_path) == {"low": set(), "high": {"low"}}


def test_c_units_call_each_other_in_one_direction():
    graph = c_unit_graph()
    assert graph["magcal_fit"] and graph["online"], "the graph found no calls"
    cycle = find_cycle(graph)
    assert cycle is None, "C units in a cycle: " + " -> ".join(cycle or [])


def test_the_python_graph_sees_local_and_relative_imports(tmp_path):
    (tmp_path / "a.py").write_text("def f():\n    from ecompass.b import g\n    return g\n")
    (tmp_path / "b.py").write_text("from . import c\nfrom ecompass.c import _hidden\nimport numpy\n")
    (tmp_path / "c.py").write_text("import ecompass.a\n_hidden = 1\n")
    graph, private = python_module_graph(tmp_path)
    assert graph == {"a": {"b"}, "b": {"c"}, "c": {"a"}}
    assert private == ["b: c._hidden"]
    assert find_cycle(graph) == ["a", "b", "c", "a"]


def test_python_modules_import_each_other_in_one_direction():
    graph, _ = python_module_graph()
    assert graph["cli"] and graph["validate"], "the graph found no imports"
    cycle = find_cycle(graph)
    assert cycle is None, "modules in a cycle: " + " -> ".join(cycle or [])


def test_no_module_takes_another_modules_private_names():
    _, private = python_module_graph()
    assert private == []
