"""The examples in the package's docstrings run and give what they show.

doctest runs on the installed modules (pytest's --doctest-modules would
import src/ecompass, which has no compiled _core)."""

import doctest
import importlib
import pkgutil

import pytest

import ecompass

MODULES = sorted(
    m.name for m in pkgutil.iter_modules(ecompass.__path__) if m.name not in ("__main__", "_core")
)
#: Modules whose docstrings carry examples: each must keep at least one.
WITH_EXAMPLES = {"compass", "hal", "magcal", "online", "simulation"}


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(f"ecompass.{name}")
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in finder.find(module, f"ecompass.{name}"):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
    if name in WITH_EXAMPLES:
        assert result.attempted > 0, f"ecompass.{name} lost its examples"


def test_the_module_list_is_complete():
    assert WITH_EXAMPLES <= set(MODULES)
