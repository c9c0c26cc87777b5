"""Count what crosses the Python->C boundary by position (docs/python-c-contract.md).

Usage: python scripts/boundary_count.py [ROOT]   (ROOT: a checkout, default this one)

Two counts over the glue (src/ecompass/_core.c, _online.c):

- positional arguments: the format units of every PyArg_ParseTuple format
  (each letter is one argument given by position; '|' ':' ';' and the
  brackets of a nested tuple are not units). A format parsed by
  PyArg_ParseTupleAndKeywords is counted as keyword arguments instead.
- positional vector slots: parameters unpacked by index from a flat
  vector, the `p[k]` / `c[k]` reads of a params buffer plus the loops that
  unpack a 3x3 block (9 each).

And one over the Python layer: literal numeric defaults (a number in the
signature instead of a name read from _core) of the callables and records
that mirror a C record: OnlineCalibrator.__init__ (EC_ONLINE_CONFIG_DEFAULT),
simulation.simulate and scenarios.Scenario's simulation fields
(EC_SIM_CONFIG_DEFAULT), sensors.SensorModel (EC_SENSOR_IDEAL).
"""

import ast
import pathlib
import re
import sys

HERE = pathlib.Path(__file__).resolve().parents[1]


def _units(fmt: str) -> int:
    fmt = fmt.split(":")[0].split(";")[0]
    n, i = 0, 0
    while i < len(fmt):
        ch = fmt[i]
        if ch in "|$()":
            i += 1
            continue
        n += 1
        i += 1
        while i < len(fmt) and fmt[i] in "#&!*":  # modifiers of the unit before
            i += 1
    return n


def glue_counts(root=HERE):
    positional = keyword = slots = 0
    for path in (root / "src" / "ecompass" / n for n in ("_core.c", "_online.c")):
        text = path.read_text()
        for kind, fmt in re.findall(
            r"PyArg_ParseTuple(AndKeywords)?\(\s*\w+,\s*(?:\w+,\s*)?"
            r"\"([^\"]*)\"",
            text,
        ):
            if kind:
                keyword += _units(fmt)
            else:
                positional += _units(fmt)
        # indexed reads of a flat parameter vector: `= p[3]`, `= c[0]`, `= p[5 + i]`
        slots += len(re.findall(r"=\s*[pc]\[\d+\]", text))
        slots += 9 * len(re.findall(r"=\s*[pc]\[\d+ \+ i\]", text))
    return positional, keyword, slots


SIM_FIELDS = (
    "field_ut",
    "inclination_deg",
    "hard_iron_ut",
    "soft_iron",
    "counts_per_g",
    "counts_per_ut",
    "accel_noise_g",
    "mag_noise_ut",
)


def _numbers(node):
    return [
        c.value
        for c in ast.walk(node)
        if isinstance(c, ast.Constant)
        and isinstance(c.value, (int, float))
        and not isinstance(c.value, bool)
    ]


def duplicated_defaults(root=HERE):
    found = []
    for rel, name, only in (
        ("online.py", "__init__", None),
        ("simulation.py", "simulate", None),
        ("scenarios.py", "Scenario", SIM_FIELDS),
        ("sensors.py", "SensorModel", None),
    ):
        tree = ast.parse((root / "src" / "ecompass" / rel).read_text())
        for node in ast.walk(tree):
            pairs = []
            if isinstance(node, ast.FunctionDef) and node.name == name:
                a = node.args
                pairs = list(
                    zip(a.args[len(a.args) - len(a.defaults) :], a.defaults, strict=True)
                ) + [
                    (k, d)
                    for k, d in zip(a.kwonlyargs, a.kw_defaults, strict=True)
                    if d is not None
                ]
                pairs = [(arg.arg, d) for arg, d in pairs]
            elif isinstance(node, ast.ClassDef) and node.name == name:
                pairs = [
                    (s.target.id, s.value)
                    for s in node.body
                    if isinstance(s, ast.AnnAssign)
                    and s.value is not None
                    and isinstance(s.target, ast.Name)
                ]
            for arg, default in pairs:
                nums = _numbers(default)
                if nums and (only is None or arg in only):
                    found.append(f"{rel}:{name}:{arg}={nums}")
    return found


if __name__ == "__main__":
    root = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else HERE
    positional, keyword, slots = glue_counts(root)
    dups = duplicated_defaults(root)
    print(f"positional arguments (PyArg_ParseTuple units): {positional}")
    print(f"keyword arguments (PyArg_ParseTupleAndKeywords units): {keyword}")
    print(f"positional vector slots (parameters read by index): {slots}")
    print(f"literal defaults repeating C defaults: {len(dups)}")
    for d in dups:
        print(f"  {d}")
