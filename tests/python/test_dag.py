"""The units of the C core and the modules of the package call each other in
one direction: the graph of who uses whom has no cycle. A cycle means a
maintainer cannot read, test or move one unit without the other; the layer
order is written in c/src/magcal_internal.h and docs/maintainers.md; the
graphs are scripts/module_map.py's. The test modules, too, import shared
helper modules, never each other."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
from module_map import c_unit_graph, find_cycle, python_module_graph  # noqa: E402


def test_the_cycle_finder_finds_a_cycle_and_passes_a_dag():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_the_c_graph_sees_a_call_into_another_unit(tmp_path):
    (tmp_path / "low.c").write_text("int ec_low(void)\n{\n    return 1; /* ec_high() */\n}\n")
    (tmp_path / "high.c").write_text(
        "int ec_high(void)\n{\n    return ec_low() + 1;\n}\n"
        "static int ec_local(void) { return ec_high(); }\n"
    )
    assert c_unit_graph(tmp_path) == {"low": set(), "high": {"low"}}


def test_c_units_call_each_other_in_one_direction():
    graph = c_unit_graph()
    assert graph["magcal_fit"] and graph["online"], "the graph found no calls"
    cycle = find_cycle(graph)
    assert cycle is None, "C units in a cycle: " + " -> ".join(cycle or [])


def test_the_python_graph_sees_local_and_relative_imports(tmp_path):
    (tmp_path / "a.py").write_text("def f():\n    from ecompass.b import g\n    return g\n")
    (tmp_path / "b.py").write_text(
        "from . import c\nfrom ecompass.c import _hidden\nimport numpy\n"
    )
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


def imported_test_modules(folder: Path) -> dict[str, set[str]]:
    """test module -> the test_* modules it imports (at any depth)."""
    out: dict[str, set[str]] = {}
    for path in sorted(folder.glob("test_*.py")):
        names: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names.add(node.module.split(".")[0])
        out[path.stem] = {n for n in names if n.startswith("test_") and n != path.stem}
    return out


def test_the_test_import_finder_sees_a_test_module_import(tmp_path):
    (tmp_path / "test_a.py").write_text("def test_x():\n    from test_b import helper\n")
    (tmp_path / "test_b.py").write_text("import helpers\nhelper = 1\n")
    assert imported_test_modules(tmp_path) == {"test_a": {"test_b"}, "test_b": set()}


def test_test_modules_share_helper_modules_not_each_other():
    """What two test modules share lives in a helper module (cli_run.py,
    real_logs.py, ...): importing a test module runs its collection-time
    code and ties the two files together (docs/maintainers.md)."""
    imports = imported_test_modules(Path(__file__).resolve().parent)
    assert len(imports) > 10, "the finder found no test modules"
    assert {m: sorted(i) for m, i in imports.items() if i} == {}
