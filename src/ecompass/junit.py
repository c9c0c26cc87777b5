"""JUnit XML of a validation run, for CI viewers (``validate --junit``).

The layout is the Apache Ant JUnit format in its strictest published form
(the windyroad JUnit.xsd that Jenkins' JUnit and xUnit plugins, GitLab and
the GitHub reporter actions read; docs/ci.md):

- ``<testsuites>`` holding one ``<testsuite>`` named after the suite
  (``default`` for the built-in one, a suite file's name without its
  extension), with ``package`` (the same name), ``id`` 0, ``timestamp``
  (UTC, to the second), ``hostname``, ``tests``, ``failures``, ``errors``
  and ``time`` (s);
- ``<properties>``: the ecompass version, the suite's SHA-256, the two
  algorithms and the selection the run was given;
- one ``<testcase>`` per scenario run, ``classname`` SUITE.FRAME (viewers
  group by it), ``name`` the scenario, ``time`` its seconds;
- a scenario that failed its checks has one ``<failure>``: ``message`` every
  failing figure with its value and its bound (``;``-separated), ``type``
  ``threshold`` when each is a figure over its bound and ``verdict`` when
  one is the calibration's acceptance (rejected, or accepted when it must
  not be, a false accept); its text is those lines, then the scenario's
  figures;
- a scenario whose algorithm gave no usable output (crashed, timed out,
  malformed) has one ``<error type="algorithm">`` with the reason;
- ``<system-out>``: the table the terminal shows; ``<system-err>`` empty.

A scenario left out by ``--select``, ``--tag``, ``--frame`` or ``--only`` is
not run and not listed (as pytest leaves out deselected tests); a scenario
that is run is never skipped, so no ``<skipped>`` appears (the Ant schema
has none). Every name is escaped as on the terminal (ecompass.text), so no
scenario name can put a character XML 1.0 forbids into the file; the file
is ASCII (other characters as references).
"""

from __future__ import annotations

import datetime
import re
import socket
import xml.etree.ElementTree as ET

from ecompass.text import printable
from ecompass.validate import ScenarioResult, ValidationReport

#: A failure line that names a figure, its value and its bound
#: (validate._bound and the degenerate-rows check).
_FIGURE = re.compile(r"^[a-z_0-9]+ = .*\((max|min) [^)]*\)$")


def _seconds(t_s: float) -> str:
    """xs:decimal: fixed point, never an exponent."""
    return f"{max(float(t_s), 0.0):.3f}"


def _figures(r: ScenarioResult) -> list[str]:
    """The scenario's scalar figures, one ``name = value`` a line."""
    out = []
    for key, value in r.metrics.items():
        if isinstance(value, bool) or value is None:
            out.append(f"{key} = {value}")
        elif isinstance(value, (int, float)):
            out.append(f"{key} = {value:.6g}")
        elif isinstance(value, str):
            out.append(f"{key} = {printable(value)}")
    return out


def _testcase(parent: ET.Element, suite: str, r: ScenarioResult) -> None:
    case = ET.SubElement(
        parent,
        "testcase",
        name=printable(r.name),
        classname=f"{suite}.{printable(r.frame)}",
        time=_seconds(r.time_s),
    )
    if r.passed:
        return
    lines = [printable(f) for f in r.failures]
    if not r.metrics:  # scored nothing: the algorithm's output was unusable
        el = ET.SubElement(case, "error", message="; ".join(lines), type="algorithm")
        el.text = "\n".join(lines)
        return
    kind = "threshold" if all(_FIGURE.match(f) for f in lines) else "verdict"
    el = ET.SubElement(case, "failure", message="; ".join(lines), type=kind)
    el.text = "\n".join(lines + [""] + _figures(r))


def properties(rep: ValidationReport) -> list[tuple[str, str]]:
    """(name, value) of the run: what a CI record needs to tell two runs apart."""
    out = [
        ("ecompass_version", rep.ecompass_version),
        ("suite", rep.suite_name),
        ("suite_sha256", rep.suite_sha256),
        ("algorithm.ecompass", rep.algorithms.get("ecompass", "")),
        ("algorithm.calibration", rep.algorithms.get("calibration", "")),
    ]
    for key, value in rep.selection.items():
        out.append((f"selection.{key}", " ".join(value) if isinstance(value, list) else str(value)))
    return [(k, printable(v)) for k, v in out]


def junit_xml(rep: ValidationReport) -> str:
    """The report as a JUnit XML document (see the module docstring)."""
    from ecompass.report import text_table

    suite = printable(rep.suite_name) or "suite"
    errors = sum(1 for r in rep.results if not r.passed and not r.metrics)
    root = ET.Element("testsuites")
    ts = ET.SubElement(
        root,
        "testsuite",
        name=suite,
        package=suite,
        id="0",
        timestamp=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S"),
        hostname=printable(socket.gethostname()) or "localhost",
        tests=str(len(rep.results)),
        failures=str(rep.n_failed - errors),
        errors=str(errors),
        time=_seconds(sum(r.time_s for r in rep.results)),
    )
    props = ET.SubElement(ts, "properties")
    for name, value in properties(rep):
        ET.SubElement(props, "property", name=name, value=value)
    for r in rep.results:
        _testcase(ts, suite, r)
    ET.SubElement(ts, "system-out").text = text_table(rep)
    ET.SubElement(ts, "system-err")
    ET.indent(root)
    data: bytes = ET.tostring(root, encoding="us-ascii")  # bytes: any encoding but "unicode"
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + data.decode("ascii") + "\n"
