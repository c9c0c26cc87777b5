"""How the CLI reads its input: standard input like a file, RFC 4180
quoting, the schema's saturated flag, a pipe like a file, the bounds on
lines and files, one stderr line on error, ASCII numbers only.

Commands run in-process through ``main(argv)`` (warnings are errors);
standard input is replaced by a byte stream where a test reads it, and a
real pipe (subprocess) is used where the pipe itself is the point.
"""

import io
import subprocess
import sys

import numpy as np
import pytest
from cli_run import run

import ecompass
from ecompass.cli import main


def refused(result, *fragments):
    code, out, err = result
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("ecompass: error: "), err
    for fragment in fragments:
        assert fragment in err, err


def with_stdin(monkeypatch, data: bytes):
    """Standard input holding ``data``, with a binary buffer as a real one has."""
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))


def sim_csv(path, n=300, seed=3, **kw):
    ecompass.simulate("ned", n=n, seed=seed, orientations="uniform", **kw).to_csv(path)
    return path


# -- standard input is read like the same file by name ----------------------


def test_accel_calibration_reads_stdin_like_the_file(tmp_path, capsys, monkeypatch):
    path = sim_csv(tmp_path / "s.csv", n=200)
    by_name = run(["calibrate", "--sensor", "accel", path], capsys)
    assert by_name[0] == 0, by_name[2]
    with_stdin(monkeypatch, path.read_bytes())
    piped = run(["calibrate", "--sensor", "accel", "-"], capsys)
    assert piped == by_name


# -- RFC 4180 quoting in headers and cells ----------------------------------

PHYPHOX_HEADER = (
    '"Time (s)","Acceleration x (m/s^2)","Acceleration y (m/s^2)",'
    '"Acceleration z (m/s^2)","Magnetic field x (\u00b5T)",'
    '"Magnetic field y (\u00b5T)","Magnetic field z (\u00b5T)"'
)


def _phyphox_rows(n=50):
    sim = ecompass.simulate("ned", n=n, seed=5, orientations="uniform")
    accel = sim.accel_g.astype(float) * 9.80665
    mag = sim.mag_ut.astype(float)
    return [
        [f"{0.01 * i:.2f}", *(f"{v:.6f}" for v in accel[i]), *(f"{v:.4f}" for v in mag[i])]
        for i in range(n)
    ]


def test_quoted_phyphox_header_reads_as_the_same_names_unquoted(tmp_path, capsys):
    rows = _phyphox_rows()
    plain = tmp_path / "plain.csv"
    plain.write_text(
        PHYPHOX_HEADER.replace('"', "") + "\n" + "".join(",".join(r) + "\n" for r in rows),
        encoding="utf-8",
    )
    quoted = tmp_path / "quoted.csv"
    quoted.write_text(
        PHYPHOX_HEADER + "\n" + "".join(",".join(r) + "\n" for r in rows), encoding="utf-8"
    )
    want = run(["heading", "--frame", "ned", plain], capsys)
    assert want[0] == 0, want[2]
    assert "m/s2" in want[2] and "uT" in want[2]
    got = run(["heading", "--frame", "ned", quoted], capsys)
    assert got[0] == 0, got[2]
    assert got[1] == want[1]
    assert got[1].splitlines()[0].startswith("Time (s),roll_deg,")
    assert got[2].replace("quoted.csv", "plain.csv") == want[2]


def test_quoted_cells_may_hold_the_delimiter_a_hash_and_a_doubled_quote(tmp_path, capsys):
    rows = _phyphox_rows(20)
    plain = tmp_path / "plain.csv"
    plain.write_text(
        "note,"
        + PHYPHOX_HEADER.replace('"', "")
        + "\n"
        + "".join("x," + ",".join(r) + "\n" for r in rows),
        encoding="utf-8",
    )
    quoted = tmp_path / "quoted.csv"
    cells = ['"a, b # not a comment"', '"say ""hi"""', '""']
    quoted.write_text(
        '"note, free text",'
        + PHYPHOX_HEADER
        + "\n"
        + "".join(
            cells[i % 3]
            + ","
            + ",".join(f'"{c}"' if i % 2 else c for c in r)
            + ("  # a comment\n" if i == 4 else "\n")
            for i, r in enumerate(rows)
        ),
        encoding="utf-8",
    )
    want = run(["heading", "--frame", "ned", plain], capsys)
    got = run(["heading", "--frame", "ned", quoted], capsys)
    assert want[0] == 0 and got[0] == 0, got[2]
    assert got[1] == want[1]


@pytest.mark.parametrize(
    "line, fragment",
    [
        ('"0.5,1,2,3,4,5,6', "a quote is not closed"),
        ('0.5,"1"x,2,3,4,5,6', "text after a closing quote"),
    ],
)
def test_malformed_quotes_are_refused_naming_the_line(line, fragment, tmp_path, capsys):
    rows = _phyphox_rows(3)
    path = tmp_path / "bad.csv"
    path.write_text(
        PHYPHOX_HEADER + "\n" + ",".join(rows[0]) + "\n" + line + "\n", encoding="utf-8"
    )
    refused(run(["heading", "--frame", "ned", path], capsys), "bad.csv: line 3", fragment)


# -- the schema's saturated column: one status, file and pipe alike --------

ECOMPASS = [sys.executable, "-W", "error", "-m", "ecompass"]


def _saturated_log(tmp_path):
    path = tmp_path / "sat.csv"
    assert (
        main(
            [
                "simulate",
                "--frame",
                "ned",
                "--n",
                "400",
                "--seed",
                "9",
                "--orientations",
                "uniform",
                "--accel-range-g",
                "0.6",
                "-o",
                str(path),
            ]
        )
        == 0
    )
    return path


def _cells(text):
    lines = text.splitlines()
    head = lines[0].split(",")
    return head, [dict(zip(head, line.split(","), strict=True)) for line in lines[1:]]


def test_saturated_rows_get_their_own_status_from_a_file_and_a_pipe(tmp_path):
    path = _saturated_log(tmp_path)
    _, rows_in = _cells(path.read_text())
    flagged = [r["saturated"] != "0" for r in rows_in]
    assert 0 < sum(flagged) < len(flagged)
    by_name = subprocess.run(
        ECOMPASS + ["heading", "--frame", "ned", str(path)], capture_output=True, check=True
    ).stdout
    with open(path, "rb") as f:
        piped = subprocess.run(
            ECOMPASS + ["heading", "--frame", "ned", "-"], stdin=f, capture_output=True, check=True
        ).stdout
    assert piped == by_name
    # the rows not flagged: as the same log with its flags cleared
    cleared = tmp_path / "cleared.csv"
    head, _ = _cells(path.read_text())
    k = head.index("saturated")
    cleared.write_text(
        "".join(
            ",".join(c if i != k or n == 0 else "0" for i, c in enumerate(line.split(","))) + "\n"
            for n, line in enumerate(path.read_text().splitlines())
        )
    )
    plain = subprocess.run(
        ECOMPASS + ["heading", "--frame", "ned", str(cleared)],
        capture_output=True,
        check=True,
        text=True,
    ).stdout
    _, got = _cells(by_name.decode())
    _, want = _cells(plain)
    for flag, g, w in zip(flagged, got, want, strict=True):
        if flag:
            assert g["status"] == "saturated"
            assert all(g[c] == "nan" for c in g if c != "status"), g
        else:
            assert g == w


# -- a pipe refuses what the file refuses, and says why ---------------------

SCHEMA6 = "accel_x_g,accel_y_g,accel_z_g,mag_x_ut,mag_y_ut,mag_z_ut"
ROW6 = "0,0,1,20,0,40"

NOT_READ_ALIKE = {
    "invalid-utf8": (
        f"{SCHEMA6}\n{ROW6}\n0,0,1,20,\xff,40\n{ROW6}\n".encode("latin-1"),
        "line 3: not UTF-8 text",
    ),
    "nul-in-unused-column": (
        f"{SCHEMA6},note\n{ROW6},a\n{ROW6},\0\n{ROW6},b\n".encode(),
        "line 3: a NUL byte",
    ),
    "duplicated-column": (
        f"{SCHEMA6},mag_z_ut\n{ROW6},40\n".encode(),
        "column 'mag_z_ut' appears twice",
    ),
    "no-units": (
        b"# a comment\nax,ay,az,mx,my,mz\n" + ROW6.encode() + b"\n",
        "the header does not state the unit of ax,ay,az",
    ),
    "unclosed-quote-in-the-header": (
        b'# a comment\n\n"accel_x_g,' + SCHEMA6[10:].encode() + b"\n" + ROW6.encode() + b"\n",
        "line 3: a quote is not closed",
    ),
}


@pytest.mark.parametrize("case", sorted(NOT_READ_ALIKE))
def test_a_stream_refuses_what_the_file_refuses_with_the_same_message(case, tmp_path, capsys):
    data, fragment = NOT_READ_ALIKE[case]
    path = tmp_path / "in.csv"
    path.write_bytes(data)
    whole = run(["heading", "--frame", "ned", path], capsys)
    refused(whole, fragment)
    streamed = run(["heading", "--frame", "ned", "--follow", path], capsys)
    refused(streamed, fragment)
    assert streamed[2] == whole[2]


def test_a_real_pipe_refuses_a_row_that_is_not_text(tmp_path):
    data, fragment = NOT_READ_ALIKE["invalid-utf8"]
    done = subprocess.run(
        ECOMPASS + ["heading", "--frame", "ned", "-"], input=data, capture_output=True, timeout=120
    )
    assert done.returncode == 2
    assert done.stderr.decode() == f"ecompass: error: <stdin>: {fragment}\n"
    assert (
        done.stdout.decode().splitlines()[1:]
        == subprocess.run(
            ECOMPASS + ["heading", "--frame", "ned", "-"],
            capture_output=True,
            input=f"{SCHEMA6}\n{ROW6}\n".encode(),
            check=True,
            timeout=120,
        )
        .stdout.decode()
        .splitlines()[1:]
    )


@pytest.mark.parametrize("extra", [[], ["--declination-deg", "3"]])
@pytest.mark.parametrize("header", [SCHEMA6, "time," + SCHEMA6, "Raw:"])
def test_a_header_only_stream_writes_the_header_as_the_file_does(header, extra, tmp_path, capsys):
    path = tmp_path / "head.csv"
    path.write_text(header + "\n" if header != "Raw:" else "Raw:1,2\n")
    whole = run(["heading", "--frame", "ned", *extra, path], capsys)
    streamed = run(["heading", "--frame", "ned", *extra, "--follow", path], capsys)
    assert whole[0] == 0 and whole[1].count("\n") == 1, whole
    assert streamed[:2] == whole[:2]


# -- bounds: a streamed line, a whole file ----------------------------------


def test_a_streamed_line_beyond_the_bound_is_refused_naming_it(tmp_path, capsys):
    path = tmp_path / "long.csv"
    path.write_bytes(SCHEMA6.encode() + b"\n" + ROW6.encode() + b"\n" + b"7" * 3_000_000 + b"\n")
    code, out, err = run(["heading", "--frame", "ned", "--follow", path], capsys)
    refused((code, out, err), "line 3: longer than 1 MiB")
    assert len(out.splitlines()) == 2  # the header and the row before it


def test_a_stream_without_line_ends_is_refused_at_the_bound(tmp_path, capsys):
    path = tmp_path / "blob.bin"
    path.write_bytes(b"x" * 3_000_000)
    refused(
        run(["heading", "--frame", "ned", "--follow", path], capsys), "line 1: longer than 1 MiB"
    )


def test_whole_file_reads_are_bounded(tmp_path, capsys, monkeypatch):
    from ecompass import csvio

    path = sim_csv(tmp_path / "s.csv", n=100)
    size = path.stat().st_size
    monkeypatch.setattr(csvio, "MAX_INPUT_BYTES", 4096)
    assert size > 4096
    for argv in (
        ["heading", "--frame", "ned", path],
        ["calibrate", path],
        ["heading", "--frame", "ned", "--calibration", path, path],
    ):
        refused(run(argv, capsys), f"{path}: larger than 4 KiB")
    with_stdin(monkeypatch, path.read_bytes())
    refused(run(["calibrate", "-"], capsys), "<stdin>: larger than 4 KiB")
    monkeypatch.setattr(csvio, "MAX_INPUT_BYTES", size)
    assert run(["calibrate", path], capsys)[0] in (0, 1)


@pytest.mark.parametrize(
    "device, fragment", [("/dev/zero", "line 1: a NUL byte"), ("/dev/urandom", "not UTF-8 text")]
)
@pytest.mark.parametrize(
    "argv",
    [
        ["heading", "--frame", "ned", "{}"],
        ["calibrate", "{}"],
        ["calibrate", "--calibration", "{}", "x.csv"],
    ],
)
def test_endless_devices_are_refused_in_their_first_chunk(device, fragment, argv, tmp_path):
    import resource

    def cap():  # the machine's memory is not the bound
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    if argv[1] == "--calibration":
        argv = [
            "heading",
            "--frame",
            "ned",
            "--calibration",
            device,
            sim_csv(tmp_path / "s.csv", n=20),
        ]
    else:
        argv = [a.format(device) for a in argv]
    done = subprocess.run(
        ECOMPASS + argv, capture_output=True, text=True, timeout=120, preexec_fn=cap
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"ecompass: error: {device}: ") and fragment in done.stderr
    assert len(done.stderr.splitlines()) == 1


# -- one stderr line on error, and a bounded one ----------------------------


def _other_style_log(tmp_path, n=300):
    """The simulation in another tool's column names (the reader prints
    what it recognised on stderr)."""
    sim = ecompass.simulate("ned", n=n, seed=4, orientations="uniform")
    path = tmp_path / "other.csv"
    rows = np.hstack([sim.accel_g, sim.mag_ut]).astype(float)
    path.write_text(
        "ax (g),ay (g),az (g),mx (uT),my (uT),mz (uT)\n"
        + "".join(",".join(f"{v:.6f}" for v in r) + "\n" for r in rows)
    )
    return path


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["heading", "--frame", "ned", "--calibration", "missing.json"], "missing.json"),
        (["calibrate", "--accel-calibration", "missing.json"], "missing.json"),
        (["hal", "detect", "--frame", "ned"], "--hemisphere"),  # checked after the log is read
    ],
)
def test_a_refused_run_on_another_style_of_log_prints_its_error_alone(
    argv, fragment, tmp_path, capsys
):
    refused(run([*argv, _other_style_log(tmp_path)], capsys), fragment)


def test_the_reader_summary_still_comes_first_when_the_run_goes_on(tmp_path, capsys):
    path = _other_style_log(tmp_path)
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    assert code == 0 and err.splitlines() == [
        f"ecompass: {path}: 300 rows, comma-delimited, header; accel ax (g),ay (g),az (g) in g "
        "(header); mag mx (uT),my (uT),mz (uT) in uT (header)"
    ]
    code, out, err = run(["calibrate", "-o", tmp_path / "cal.json", path], capsys)
    lines = err.splitlines()
    assert code in (0, 1) and len(lines) >= 2
    assert lines[0].startswith(f"ecompass: {path}: 300 rows") and lines[1].startswith(
        "ecompass: model "
    )


def test_an_error_naming_a_hundred_thousand_columns_lists_twenty(tmp_path, capsys):
    path = tmp_path / "wide.csv"
    n = 100_000
    path.write_text(",".join(f"c{i}" for i in range(n)) + "\n" + ",".join(["1"] * n) + "\n")
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    refused((code, out, err), "'c0', 'c1'", f"and {n - 20} more")
    assert len(err) < 1000


def test_every_error_line_is_capped(tmp_path, capsys):
    code, out, err = run(
        [
            "heading",
            "--frame",
            "ned",
            "--columns",
            "x" * 100_000 + "=1",
            _other_style_log(tmp_path, n=5),
        ],
        capsys,
    )
    refused((code, out, err), "--columns", "more characters)")
    assert len(err) < 2100


# -- numbers are ASCII decimal numbers --------------------------------------

NOT_ASCII_NUMBERS = ["1_0", "\u0661", "\uff14\uff10", "1\u0660"]  # '1_0', Arabic-Indic, fullwidth


@pytest.mark.parametrize("value", NOT_ASCII_NUMBERS)
@pytest.mark.parametrize("option", ["--n", "--seed", "--field-ut", "--hard-iron-ut"])
def test_options_take_only_ascii_decimal_numbers(option, value, capsys):
    if option == "--hard-iron-ut":
        value = f"{value},0,0"
    argv = ["simulate", "--frame", "ned", option, value] + ([] if option == "--n" else ["--n", "5"])
    refused(run(argv, capsys), repr(value))


@pytest.mark.parametrize("value", NOT_ASCII_NUMBERS)
def test_log_cells_take_only_ascii_decimal_numbers(value, tmp_path, capsys):
    path = tmp_path / "cells.csv"
    path.write_text(f"{SCHEMA6}\n{ROW6}\n0,0,1,{value},0,40\n", encoding="utf-8")
    want = f"cells.csv: line 3, column 4 ('mag_x_ut'): not a number: {value!r}"
    for command in (["heading", "--frame", "ned"], ["calibrate"]):
        refused(run([*command, path], capsys), want)
    refused(run(["heading", "--frame", "ned", "--follow", path], capsys), want)


@pytest.mark.parametrize("value", NOT_ASCII_NUMBERS)
def test_saturated_flags_and_poses_take_only_ascii_numbers(value, tmp_path, capsys):
    path = tmp_path / "flags.csv"
    path.write_text(f"{SCHEMA6},saturated\n{ROW6},0\n{ROW6},{value}\n", encoding="utf-8")
    refused(run(["heading", "--frame", "ned", path], capsys), "'saturated'", "not a number")
    poses = tmp_path / "poses.csv"
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    for i, pose in enumerate(["x_down", "x_up", "y_down", "y_up", "z_down", "z_up"]):
        lines.append(f"{pose},{value if i == 2 else 1},0,0,20,0,40")
    poses.write_text("\n".join(lines) + "\n", encoding="utf-8")
    refused(run(["hal", "solve", "--frame", "ned", poses], capsys), "line 4: non-numeric value")


@pytest.mark.parametrize("value", NOT_ASCII_NUMBERS)
def test_raw_lines_with_other_digits_are_malformed(value, tmp_path, capsys):
    path = tmp_path / "raw.txt"
    path.write_text(
        f"Raw:0,0,8192,0,0,0,200,0,400\nRaw:0,0,8192,0,0,0,{value},0,400\n", encoding="utf-8"
    )
    code, out, err = run(["heading", "--frame", "ned", path], capsys)
    assert code == 0 and len(out.splitlines()) == 2, err
    assert "1 malformed Raw: lines skipped" in err


def test_a_column_position_is_an_ascii_number(tmp_path, capsys):
    path = tmp_path / "plain.txt"
    path.write_text("0 0 1 20 0 40\n")
    cols = "accel_x=1,accel_y=2,accel_z=3,mag_x=4,mag_y=5,mag_z=\u0666"
    refused(
        run(
            [
                "heading",
                "--frame",
                "ned",
                "--columns",
                cols,
                "--accel-unit",
                "g",
                "--mag-unit",
                "ut",
                path,
            ],
            capsys,
        ),
        "mag_z=\u0666",
    )


def test_a_quoted_time_name_holding_a_comma_stays_one_output_column(tmp_path, capsys):
    rows = _phyphox_rows(5)
    path = tmp_path / "t.csv"
    path.write_text(
        PHYPHOX_HEADER.replace('"Time (s)"', '"Time (s, ""UTC"")"')
        + "\n"
        + "".join(",".join(r) + "\n" for r in rows),
        encoding="utf-8",
    )
    for extra in ([], ["--follow"]):
        code, out, err = run(["heading", "--frame", "ned", *extra, path], capsys)
        assert code == 0, err
        import csv

        table = list(csv.reader(io.StringIO(out)))
        assert table[0][0] == 'Time (s, "UTC")' and table[0][1] == "roll_deg"
        assert {len(r) for r in table} == {len(table[0])}
        assert [r[0] for r in table[1:]] == [r[0] for r in rows]


def test_a_quoted_six_pose_header_reads_as_unquoted(tmp_path, capsys):
    lines = [
        "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z",
        "x_down,1,0,0,32,0,38",
        "x_up,-1,0,0,32,0,-38",
        "y_down,0,1,0,32,-38,0",
        "y_up,0,-1,0,32,38,0",
        "z_down,0,0,1,32,0,38",
        "z_up,0,0,-1,-32,0,38",
    ]
    plain, quoted = tmp_path / "plain.csv", tmp_path / "quoted.csv"
    plain.write_text("\n".join(lines) + "\n")
    quoted.write_text(
        ",".join(f'"{n}"' for n in lines[0].split(","))
        + "\n"
        + "\n".join(f'"{r.split(",", 1)[0]}",{r.split(",", 1)[1]}' for r in lines[1:])
        + "\n"
    )
    for argv in (
        ["hal", "solve", "--frame", "ned"],
        ["calibrate", "--sensor", "accel", "--counts-per-g", "1"],
    ):
        want = run([*argv, plain], capsys)
        assert want[0] in (0, 1), want[2]
        assert run([*argv, quoted], capsys)[:2] == want[:2]


RAW_LINE = "Raw:0,0,8192,0,0,0,200,0,400"
READ_ALIKE = {
    "crlf": f"{SCHEMA6}\r\n{ROW6}\r\n",
    "cr-alone": f"{SCHEMA6}\r{ROW6}\r",
    "no-final-line-end": f"{SCHEMA6}\n{ROW6}",
    "a-byte-order-mark-at-the-start": f"\ufeff{SCHEMA6}\n{ROW6}\n",
    "a-byte-order-mark-inside": f"{SCHEMA6}\n\ufeff{ROW6}\n",
    "only-comments": "# a\n\n# b\n",
    "blank-lines": "\n\n\n",
    "raw-after-other-output": f"sketch v1\n{SCHEMA6}\n{RAW_LINE}\n",
    "raw-after-a-csv-header": f"{SCHEMA6}\n{ROW6}\n{RAW_LINE}\n",
    "a-second-header": f"{SCHEMA6}\n{ROW6}\n{SCHEMA6}\n",
}


@pytest.mark.parametrize("case", sorted(READ_ALIKE))
def test_a_stream_gives_the_answer_of_the_whole_file(case, tmp_path, capsys):
    path = tmp_path / "in.csv"
    path.write_bytes(READ_ALIKE[case].encode())
    whole = run(["heading", "--frame", "ned", path], capsys)
    streamed = run(["heading", "--frame", "ned", "--follow", path], capsys)
    assert streamed[0] == whole[0], (whole, streamed)
    if whole[0] == 2:
        assert streamed[2] == whole[2]
    else:
        assert streamed[1] == whole[1]


def test_a_long_line_in_many_chunks_is_searched_once(monkeypatch):
    """The line-end search sees each byte once (it saw the kept partial line
    again with every chunk: quadratic in the line's length)."""
    from ecompass import sources

    searched = []

    class Counting:
        def split(self, data):
            searched.append(len(data))
            return sources.re.compile(rb"\r\n|\r|\n").split(data)

    monkeypatch.setattr(sources, "_LINE_END", Counting())
    p = sources.LineParser("<test>", need=("accel", "mag"), strict=True)
    chunk = b"7" * 1000
    assert p.feed(SCHEMA6.encode() + b"\n") == []
    for _ in range(1000):  # a 10^6-byte line, under the bound
        assert p.feed(chunk) == []
    with pytest.raises(ecompass.InputError, match="<test>: line 2: 1 fields, the header has 6"):
        p.feed(b"\n")
        p.finish()
    assert sum(searched) <= 1_000_000 + 1000 + len(SCHEMA6) + 1
