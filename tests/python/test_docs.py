"""Every example of README.md and docs/*.md runs and shows what it prints.

The examples are cog blocks (scripts/docgen.py). Each document is
regenerated into a copy, in a subprocess as `make docs` does, and compared
with the committed text: every word exact, numbers within docgen's stated
tolerance. A fenced block outside a cog block must be on the short list of
those that cannot run inside a test (the build itself)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Blocks shown but not run here, with why: they are the build and test
#: commands that make test itself runs, or a header/CMake excerpt.
NOT_RUN = {
    ("README.md", "make demo"): "make demo and make test are the whole build",
    ("README.md", "c/include/ecompass/"): "the repository layout, not a command",
    (
        "README.md",
        "pip install ecompass",
    ): "installs from the package index; test_packaging.py installs the sdist into a fresh venv",
    (
        "live.md",
        "╭",
    ): "a live display's frame captured in tmux; test_terminal_display_in_tmux checks its rows",
    ("fuzzing.md", "make test-fuzz"): "make test runs test-fuzz; make fuzz takes minutes",
    ("target.md", "machine: "): "bench output: instruction counts bench_m4f.py prints",
    ("target.md", "/* Stack: "): "an excerpt of online.h",
    ("target.md", "cmake -S . -B build/rel"): "make test's consumer check installs the package",
    ("target.md", "find_package(ecompass"): "make test's consumer check builds against it",
    ("testing.md", "make test-stress"): "20 rounds of the suite take hours; make test runs it once",
    (
        "validation.md",
        "import csv, math, os, sys",
    ): "the worked external eCompass: test_validation_doc.py runs it through validate",
}


def _docgen():
    if str(ROOT / "scripts") not in sys.path:
        sys.path.insert(0, str(ROOT / "scripts"))
    import cogapp  # noqa: F401  (the tool must be installed: the test extra)
    import docgen

    return docgen


def _fences_outside_cog(text):
    """(first line of the block, line number) of fenced blocks outside cog."""
    out, in_cog, in_fence = [], False, False
    lines = text.splitlines()
    for i, line in enumerate(lines, 1):
        if "[[[cog" in line:
            in_cog = True
        elif "[[[end]]]" in line:
            in_cog = False
        elif line.startswith("```"):
            if not in_fence and not in_cog:
                out.append((lines[i] if i < len(lines) else "", i))
            in_fence = not in_fence
    return out


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_fenced_block_is_generated_or_listed(doc):
    for first, line_no in _fences_outside_cog(doc.read_text()):
        listed = [
            why
            for (name, start), why in NOT_RUN.items()
            if name == doc.name and first.startswith(start)
        ]
        assert listed, f"{doc.name}:{line_no}: a block not made by a run ({first!r})"


GENERATED = [d for d in DOCS if "[[[cog" in d.read_text()]
#: A document with a C example (docgen.c) is regenerated only where cc is.
GENERATED_PARAMS = [
    pytest.param(d, marks=pytest.mark.needs_cc) if "docgen.c(" in d.read_text() else d
    for d in GENERATED
]


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory, request):
    """Every document this session checks (selected, not skipped)
    regenerated into a copy, the cog runs started together (they wait on
    subprocesses: the wall time is the slowest document's, not the sum)."""
    out = tmp_path_factory.mktemp("docs")
    runs = {}
    checked = {
        item.callspec.params["doc"].name
        for item in request.session.items
        if getattr(item, "originalname", None) == "test_the_generated_examples_are_current"
        and item.get_closest_marker("skip") is None
    }
    for doc in (d for d in GENERATED if d.name in checked):
        copy = out / doc.name
        shutil.copy(doc, copy)
        log = open(out / f"{doc.name}.log", "w+")
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "cogapp",
                "-r",
                "-I",
                str(ROOT / "scripts"),
                "-p",
                "import docgen",
                str(copy),
            ],
            stdout=log,
            stderr=subprocess.STDOUT,
            text=True,
        )
        runs[doc.name] = (proc, copy, log)
    yield runs
    for proc, _, log in runs.values():
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()


@pytest.mark.parametrize("doc", GENERATED_PARAMS, ids=lambda p: p.name)
def test_the_generated_examples_are_current(doc, regenerated):
    docgen = _docgen()
    proc, copy, log = regenerated[doc.name]
    try:
        code = proc.wait(timeout=900)  # docgen bounds each command; this, the whole document
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"regenerating {doc.name} ran over 900 s")
    log.seek(0)
    assert code == 0, f"an example of {doc.name} failed:\n{log.read()[-3000:]}"
    problems = docgen.compare(doc.read_text(), copy.read_text())
    assert not problems, (
        f"{doc.name} is not what its examples print now (make docs):\n" + "\n".join(problems)
    )


# -- the comparison itself ----------------------------------------------------


def test_compare_accepts_numbers_within_the_tolerance():
    docgen = _docgen()
    assert docgen.compare("hdg RMS 0.244 PASS", "hdg RMS 0.246 PASS") == []
    # float32 rounding of noise-free figures: below the absolute tolerance
    assert docgen.compare("roll 2.72e-06, pitch 1.53e-05", "roll 4.53e-06, pitch 3.05e-05") == []
    # column widths are not content
    assert docgen.compare("a   0.12   PASS", "a 0.121 PASS") == []


def test_compare_reports_a_number_beyond_the_tolerance():
    docgen = _docgen()
    problems = docgen.compare("static samples: 81.1 %", "static samples: 5.1 %")
    assert problems and "81.1" in problems[0]
    # 3 %: above the 2 % relative tolerance
    assert docgen.compare("hdg RMS 1.00", "hdg RMS 1.03")


def test_compare_holds_words_and_counts_exact():
    docgen = _docgen()
    assert docgen.compare("calibration: not accepted: dip_spread_too_high", "calibration: accepted")
    assert docgen.compare("ned-euler PASS", "ned-euler FAIL")
    assert docgen.compare("33 passed, 0 failed", "32 passed, 1 failed")
    assert docgen.compare("21 scenarios", "25 scenarios")
    # numbers inside names are part of the word
    assert docgen.compare("mpu6050:2g", "mpu6051:2g")


def test_compare_reports_a_missing_or_extra_line():
    docgen = _docgen()
    assert docgen.compare("a\nb\n", "a\n")
    assert docgen.compare("a\n", "a\nb\n")


def test_fold_keeps_matching_lines_and_marks_the_gaps():
    docgen = _docgen()
    assert docgen._fold(["head", "x1", "x2", "keep", "x3"], [r"^head", r"^keep"]) == [
        "head",
        "...",
        "keep",
        "...",
    ]


def test_commands_join_continuations_and_skip_comments():
    docgen = _docgen()
    assert docgen._commands("# note\nfoo \\\n    --bar 1\nbaz  # trailing\n") == [
        ("foo \\\n    --bar 1", "foo      --bar 1"),
        ("baz  # trailing", "baz  # trailing"),
    ]


def test_magcal_header_states_the_core_default_limits():
    """A 'default N' in ec_magcal_limits' comments is the value the core uses."""
    import re as _re

    from ecompass import _core

    header = (ROOT / "c" / "include" / "ecompass" / "magcal.h").read_text()
    struct = header[header.index("/** Acceptance bounds") : header.index("} ec_magcal_limits;")]
    limits = _core.magcal_default_limits()
    stated = _re.findall(r"float (\w+);\s*/\*\*< default ([0-9.]+)", struct)
    assert stated, "ec_magcal_limits states no defaults"
    for field, value in stated:
        assert getattr(limits, field) == pytest.approx(float(value)), field


def test_every_listed_exception_is_still_a_block():
    """The list of blocks not run names only blocks that exist."""
    present = set()
    for doc in DOCS:
        for first, _ in _fences_outside_cog(doc.read_text()):
            present |= {
                (name, start)
                for (name, start) in NOT_RUN
                if name == doc.name and first.startswith(start)
            }
    assert present == set(NOT_RUN), sorted(set(NOT_RUN) - present)


def _cog_one(tmp_path, source):
    """A one-block document with this cog source, regenerated as make docs
    does: (the document's path, the finished cog process)."""
    doc = tmp_path / "example.md"
    doc.write_text(f"<!-- [[[cog\n{source}\n]]] -->\n<!-- [[[end]]] -->\n")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "cogapp",
            "-r",
            "-I",
            str(ROOT / "scripts"),
            "-p",
            "import docgen",
            str(doc),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    return doc, proc


def test_a_keep_pattern_that_matches_nothing_stops_the_example(tmp_path):
    """Output that changed under an example fails it, not silently folds."""
    doc, proc = _cog_one(tmp_path, 'docgen.run("echo hello", keep=[r"^goodbye"])')
    assert proc.returncode != 0
    assert "keep pattern '^goodbye' matches no line" in proc.stderr + proc.stdout


def test_a_failing_command_stops_the_example(tmp_path):
    doc, proc = _cog_one(tmp_path, 'docgen.sh("ecompass heading --frame ned no-such.csv")')
    assert proc.returncode != 0
    assert "exited 2" in proc.stderr + proc.stdout
    assert "[[[end]]]" in doc.read_text() and "```" not in doc.read_text()  # left as it was


def _cog_table(tmp_path, committed):
    """A document whose table block prints a version line and one size,
    with ``committed`` as its committed text; the text after regeneration."""
    doc = tmp_path / "sizes.md"
    doc.write_text(
        "<!-- [[[cog\n"
        "docgen.table(\"printf 'tool 1.2 build:\\\\n\\\\n| size |\\\\n| 4096 |\\\\n'\", "
        "same=r'(?m)^tool [0-9.]+')\n]]] -->\n"
        f"{committed}<!-- [[[end]]] -->\n"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "cogapp",
            "-r",
            "-I",
            str(ROOT / "scripts"),
            "-p",
            "import docgen",
            str(doc),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr + proc.stdout
    return doc.read_text().split("]]] -->\n", 1)[1], proc.stderr + proc.stdout


def test_a_size_table_for_the_same_tool_is_rewritten_from_the_run(tmp_path):
    text, _ = _cog_table(tmp_path, "tool 1.2 build:\n\n| size |\n| 4000 |\n")
    assert "| 4096 |" in text and "| 4000 |" not in text


def test_a_size_table_for_another_tool_version_is_kept_as_committed(tmp_path):
    committed = "tool 1.3 build:\n\n| size |\n| 4000 |\n"
    text, log = _cog_table(tmp_path, committed)
    assert committed in text and "| 4096 |" not in text
    assert "'tool 1.3'" in log and "'tool 1.2'" in log and "kept as committed" in log
