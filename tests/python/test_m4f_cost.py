"""The Cortex-M4F cost tools: the instruction counter (bench/m4f_count.py) on
functions of known length, and the worst-case stack analysis
(cmake/m4f/stack.py) on a graph of known answer and against the headers'
bounds. Skipped without arm-none-eabi-gcc (and unicorn for the counter)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "cmake" / "m4f"))
import stack  # noqa: E402

from ecompass.target import M4F_CFLAGS  # noqa: E402

needs_arm = pytest.mark.needs_cc("arm-none-eabi-gcc")
# the flags validate --target m4f builds with (the toolchain file's)
M4F = [*M4F_CFLAGS, f"-I{ROOT / 'c' / 'include'}"]


@pytest.fixture(scope="module")
def bench_elf(tmp_path_factory):
    out = tmp_path_factory.mktemp("m4f") / "bench_cost.elf"
    subprocess.run(
        [
            "arm-none-eabi-gcc",
            *M4F,
            *map(str, sorted((ROOT / "c" / "src").glob("*.c"))),
            str(ROOT / "bench" / "m4f" / "bench_cost.c"),
            "-nostartfiles",
            "--specs=nano.specs",
            "--specs=nosys.specs",
            "-T",
            str(ROOT / "bench" / "m4f" / "m4f_bench.ld"),
            "-Wl,--gc-sections",
            "-lm",
            "-o",
            str(out),
        ],
        check=True,
    )
    return out


@needs_arm
@pytest.mark.parametrize(
    "case, fn, expected", [(12, "bench_known_22", 22), (13, "bench_known_48", 48)]
)
def test_counter_on_functions_of_known_length(bench_elf, case, fn, expected):
    pytest.importorskip("unicorn")
    from m4f_count import count_calls

    # 22: movw; 10 x (subs, bne.w); bx lr. 48: push, bl, bl, pop + 2 x 22.
    assert count_calls(bench_elf, "bench_main", case, "bench_case", {case: fn}) == {
        case: [expected]
    }


#: x-io Fusion 1.3.3's FusionCompass on bench_cost.c's 200 samples, built the
#: same way (bench/bench_m4f.py, docs/target.md): the peer the targets name.
FUSION_HEADING_INSTRUCTIONS = 161


@needs_arm
def test_compass_calls_meet_the_cost_targets(bench_elf):
    """The cost targets, on the benchmark's samples: one eCompass call with
    every output <= 1.5 x Fusion's heading-only call (503 instructions before
    the half-angle arc-tangents), the heading alone <= 1 x; the batch per
    sample no more than the solve plus the copies of its outputs."""
    pytest.importorskip("unicorn")
    from m4f_count import count_calls

    got = {}
    for case, fn, per in (
        (1, "ec_compass_solve", 1),
        (14, "ec_compass_heading", 1),
        (2, "ec_compass_batch", 200),
    ):
        calls = count_calls(bench_elf, "bench_main", case, "bench_case", {case: fn})[case]
        assert len(calls) == (200 if per == 1 else 1)
        got[fn] = sum(calls) / len(calls) / per
    assert got["ec_compass_solve"] <= 1.5 * FUSION_HEADING_INSTRUCTIONS, got
    assert got["ec_compass_heading"] <= FUSION_HEADING_INSTRUCTIONS, got
    assert got["ec_compass_batch"] <= got["ec_compass_solve"] + 100, got


def test_thumb_widths():
    from m4f_count import _thumb_count

    # movs r0,#1 (16) ; movw r0,#10 (32: 0xf240) ; bx lr (16)
    assert (
        _thumb_count(bytes.fromhex("0120") + bytes.fromhex("40f20a00") + bytes.fromhex("7047")) == 3
    )


def _ci(path, nodes, edges):
    lines = ['graph: { title: "x.c"']
    lines += [
        f'node: {{ title: "{n}" label: "{n}\\nx.c:1:1\\n{b} bytes ({kind})" }}'
        for n, b, kind in nodes
    ]
    lines += [f'edge: {{ sourcename: "{a}" targetname: "{b}" label: "x.c:2:2" }}' for a, b in edges]
    path.write_text("\n".join(lines) + "\n}\n")


def test_stack_graph_known_answer(tmp_path):
    _ci(
        tmp_path / "a.ci",
        [
            ("ec_a", 16, "static"),
            ("x.c:helper", 32, "static"),
            ("ec_c", 8, "static"),
            ("ec_d", 4, "static"),
        ],
        [
            ("ec_a", "x.c:helper"),
            ("ec_a", "ec_c"),
            ("x.c:helper", "ec_d"),
            ("ec_c", "__indirect_call"),
        ],
    )
    frames, edges = stack.read_graph(tmp_path)
    visit = stack.worst(frames, edges, {})
    assert visit("ec_a", [])[:2] == (16 + 32 + 4, ["ec_a", "helper", "ec_d"])
    assert visit("ec_a", [])[2] is True  # the indirect call below ec_c is reported
    assert visit("ec_c", []) == (8, ["ec_c"], True)


def test_stack_refuses_recursion_and_dynamic(tmp_path):
    _ci(
        tmp_path / "r.ci",
        [("ec_a", 8, "static"), ("ec_b", 8, "static")],
        [("ec_a", "ec_b"), ("ec_b", "ec_a")],
    )
    frames, edges = stack.read_graph(tmp_path)
    with pytest.raises(stack.StackError, match="recursion"):
        stack.worst(frames, edges, {})("ec_a", [])
    _ci(tmp_path / "r.ci", [("ec_a", 8, "dynamic,bounded")], [])
    with pytest.raises(stack.StackError, match="dynamic"):
        stack.read_graph(tmp_path)


@needs_arm
def test_header_bounds_checked_against_the_build(tmp_path, capsys):
    su = tmp_path / "su"
    su.mkdir()
    for c in (ROOT / "c" / "src").glob("*.c"):
        subprocess.run(
            [
                "arm-none-eabi-gcc",
                *M4F,
                "-fstack-usage",
                "-fcallgraph-info=su",
                "-c",
                str(c),
                "-o",
                str(su / (c.stem + ".o")),
            ],
            check=True,
        )
    headers = ROOT / "c" / "include" / "ecompass"
    assert stack.main([str(su), "--headers", str(headers), "--check"]) == 0
    out = capsys.readouterr()[0]
    assert "entry points within their header bounds" in out
    # the same headers with one bound below the measured stack fail
    low = tmp_path / "h"
    shutil.copytree(headers, low)
    online = (low / "online.h").read_text()
    marker = online.split("/* Stack: <= ", 2)
    assert len(marker) == 3  # several bounds in online.h
    text = online.replace(
        online[online.index("/* Stack: <= ") :].split("\n", 1)[0],
        "/* Stack: <= 4 bytes on Cortex-M4F */",
        1,
    )
    (low / "online.h").write_text(text)
    assert stack.main([str(su), "--headers", str(low), "--check"]) == 1
    assert "EXCEEDS" in capsys.readouterr()[0]


def test_slow_fpu_instructions_decoded():
    from m4f_count import _thumb_slow

    # vsqrt.f32 s15, s0 ; vdiv.f32 s0, s15, s1 ; vmul.f32 s0, s0, s1 ; movs r0, #1
    code = bytes.fromhex("f1eec07a87eea00a20ee200a0120")
    assert _thumb_slow(code) == 2
    assert _thumb_slow(bytes.fromhex("20ee200a0120")) == 0


def _fit_driver(out, cc, flags):
    srcs = [
        *map(str, sorted((ROOT / "c" / "src").glob("*.c"))),
        str(ROOT / "bench" / "c" / "bench_fit.c"),
    ]
    subprocess.run(
        [cc, *flags, f"-I{ROOT / 'c' / 'include'}", *srcs, "-lm", "-o", str(out)], check=True
    )
    return out


#: The 10-element fit (ec_magcal_fit_algebraic) on bench_fit.c's N = 300
#: samples: ceilings ~10 % above the measured figures (docs/performance.md:
#: 1135 M4F cycles and 6.6 VDIV/VSQRT a sample; x86 711 a sample with gcc 12,
#: 658 with clang 14).
FIT_N = 300
FIT_M4F_CYCLES_PER_SAMPLE = 1250
FIT_M4F_SLOW_PER_SAMPLE = 8
FIT_X86_PER_SAMPLE = 780


@needs_arm
def test_ten_element_fit_cost_on_m4f(tmp_path):
    """Cycles counted as instructions plus 13 for each VDIV/VSQRT (14 cycles
    each on Cortex-M4F): the fold takes one square root and one division
    per column and block of rows, not per row."""
    pytest.importorskip("unicorn")
    from m4f_count import count_calls

    elf = _fit_driver(
        tmp_path / "bench_fit.elf",
        "arm-none-eabi-gcc",
        [
            *M4F_CFLAGS,
            "-nostartfiles",
            "--specs=nano.specs",
            "--specs=nosys.specs",
            "-T",
            str(ROOT / "bench" / "m4f" / "m4f_bench.ld"),
            "-Wl,--gc-sections",
        ],
    )
    slow = {}
    got = count_calls(
        elf, "bench_main", FIT_N, "bench_case", {1: "ec_magcal_fit_algebraic"}, slow=slow
    )
    assert len(got[1]) == 1 and len(slow[1]) == 1
    assert slow[1][0] <= FIT_M4F_SLOW_PER_SAMPLE * FIT_N, slow
    assert got[1][0] + 13 * slow[1][0] <= FIT_M4F_CYCLES_PER_SAMPLE * FIT_N, (got, slow)


@pytest.mark.skipif(not shutil.which("valgrind"), reason="needs valgrind")
@pytest.mark.parametrize("cc", ["cc", "clang"])
def test_ten_element_fit_x86_instructions(tmp_path, cc):
    if not shutil.which(cc):
        pytest.skip(f"no {cc}")
    sys.path.insert(0, str(ROOT / "bench"))
    from common import callgrind_inclusive

    flags = ["-std=c99", "-O3", "-fno-math-errno", "-fno-trapping-math", "-ffp-contract=off"]
    exe = _fit_driver(tmp_path / "bench_fit", cc, flags)
    got = callgrind_inclusive([exe, "once", str(FIT_N)], "ec_magcal_fit_algebraic", f"fit_{cc}")
    assert got is not None
    assert got <= FIT_X86_PER_SAMPLE * FIT_N, got
