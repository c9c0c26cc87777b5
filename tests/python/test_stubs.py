"""The extension's stubs (src/ecompass/_core.pyi) against the extension at
run time: every name _core exports is declared in the stub and every name the
stub declares exists; each record type declares exactly its fields, in order;
the online engine declares exactly its methods and attributes. The stub is
read with ast, so a name moved in the glue shows here as a named difference."""

import ast
import importlib.resources
import inspect

import pytest

from ecompass import _core


def _stub_tree():
    text = importlib.resources.files("ecompass").joinpath("_core.pyi").read_text("utf-8")
    return ast.parse(text)


def _top_level(tree):
    """Top-level declared names of the stub: functions, classes, annotated
    constants and plain assignments (type aliases)."""
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign):
            for target in node.targets:
                if isinstance(target, ast.Name):
                    names[target.id] = node
    return names


def _exported():
    """What _core exports: every public name and the underscored ones it adds
    itself (a module's own dunders excluded)."""
    return {name for name in dir(_core) if not (name.startswith("__") and name.endswith("__"))}


def _members(cls_node):
    """Names a stub class declares, in order."""
    out = []
    for node in cls_node.body:
        if isinstance(node, ast.FunctionDef):
            out.append(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.append(node.target.id)
    return out


def test_the_stub_is_installed_with_the_package():
    assert importlib.resources.files("ecompass").joinpath("_core.pyi").is_file()


def test_every_name_the_extension_exports_has_a_stub_and_vice_versa():
    declared = {name for name in _top_level(_stub_tree()) if not name.startswith("_")}
    exported = _exported()
    missing = sorted(exported - declared)
    extra = sorted(declared - exported)
    assert not missing, f"exported by _core but not in _core.pyi: {missing}"
    assert not extra, f"in _core.pyi but not exported by _core: {extra}"


def test_the_stub_aliases_are_not_extension_names():
    aliases = {name for name in _top_level(_stub_tree()) if name.startswith("_")}
    assert aliases, "the stub's private aliases were not found"
    assert not aliases & set(dir(_core))


def _record_types():
    return sorted(
        name
        for name in _exported()
        if isinstance(getattr(_core, name), type) and issubclass(getattr(_core, name), tuple)
    )


def test_record_types_are_found():
    # the structseq records of _core.c and _online.c
    names = _record_types()
    assert {"Fit", "Figures", "Calibrate", "HalSolve", "Aided", "OnlineInfo"} <= set(names)


@pytest.mark.parametrize("name", _record_types())
def test_each_record_stub_declares_its_fields_in_order(name):
    node = _top_level(_stub_tree())[name]
    assert isinstance(node, ast.ClassDef)
    fields = list(getattr(_core, name).__match_args__)
    assert fields, f"{name} has no fields at run time"
    assert _members(node) == fields


def test_the_online_engine_stub_declares_its_methods_and_attributes():
    node = _top_level(_stub_tree())["OnlineEngine"]
    assert isinstance(node, ast.ClassDef)
    # what the type itself defines (method table, getters), object's excluded
    runtime = {
        name
        for name, value in vars(_core.OnlineEngine).items()
        if inspect.ismethoddescriptor(value)
        or inspect.isgetsetdescriptor(value)
        or inspect.isdatadescriptor(value)
    }
    runtime -= {"__new__", "__init__", "__dealloc__"}
    declared = set(_members(node)) - {"__init__"}
    assert runtime == declared, (
        f"missing: {sorted(runtime - declared)}, extra: {sorted(declared - runtime)}"
    )


def test_the_module_functions_are_positional_in_the_stub():
    # METH_VARARGS / METH_NOARGS: no keywords; a glue change to keywords shows here
    tree = _top_level(_stub_tree())
    for name, node in tree.items():
        if isinstance(node, ast.FunctionDef):
            assert callable(getattr(_core, name))
            args = node.args
            assert not args.args and not args.kwonlyargs, f"{name}: not positional-only"
