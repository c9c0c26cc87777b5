"""HAL axis mapping: the six-pose procedure on simulated misaligned boards
(every proper mapping, every frame, both hemispheres, with noise and a large
hard iron), mislabelled poses, mirrors, and detection from a free-motion log."""

import json

import numpy as np
import pytest
from six_poses import pose_angles, pose_readings

import ecompass
from ecompass import InputError, hal
from ecompass.cli import main

FRAMES = ["ned", "android", "win8"]
MAPS = hal.proper_mappings()


def test_pose_angles_put_the_axis_vertical():
    for frame in FRAMES:
        for pose in hal.POSES:
            r, p, y = pose_angles(frame, pose)
            sim = ecompass.simulate(frame, roll_deg=r, pitch_deg=p, yaw_deg=y)
            a = "xyz".index(pose[0])
            g = 1.0 if frame != "android" else -1.0  # reading on an axis pointing down
            assert sim.accel_g[0][a] == pytest.approx(
                g * (1 if pose.endswith("down") else -1), abs=1e-5
            )


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("hemisphere", ["north", "south"])
def test_every_proper_mapping_is_recovered(frame, hemisphere):
    incl = 60.0 if hemisphere == "north" else -55.0
    for k, accel_map in enumerate(MAPS):
        mag_map = MAPS[(7 * k + 3) % 24]  # every mapping for each sensor, mixed
        poses = pose_readings(frame, accel_map, mag_map, incl, seed=k)
        result = hal.solve(frame, poses, hemisphere=hemisphere)
        assert result["accel"] == accel_map, (frame, accel_map)
        assert result["mag"] == mag_map, (frame, mag_map)
        assert result["proper"] == {"accel": True, "mag": True}


def test_improper_mapping_is_flagged(tmp_path, capsys):
    mirror = ["+y", "+x", "+z"]
    assert not hal.is_proper(mirror)
    poses = pose_readings("ned", mirror, ["+x", "+y", "+z"], 60.0, seed=1)
    result = hal.solve("ned", poses)
    assert result["accel"] == mirror and result["proper"]["accel"] is False
    path = tmp_path / "poses.csv"
    _write_poses(path, poses)
    assert main(["hal", "solve", "--frame", "ned", str(path)]) == 1
    assert json.loads(capsys.readouterr().out)["proper"]["accel"] is False


@pytest.mark.parametrize("wrong", ["y_down", "z_up", "x_up"])
def test_a_mislabelled_pose_is_refused_and_named(wrong):
    poses = pose_readings("win8", ["-y", "+x", "+z"], ["+z", "+x", "+y"], 60.0, seed=2)
    others = [p for p in hal.POSES if p[0] != wrong[0]]
    poses[wrong] = poses[others[0]].copy()  # recorded in another axis's pose
    with pytest.raises(InputError) as info:
        hal.solve("win8", poses)
    assert wrong in str(info.value) or others[0] in str(info.value)
    assert "looks wrong" in str(info.value) or "read the same" in str(info.value)


def test_saturating_negation():
    out = hal.apply(["-x", "-y", "+z"], np.array([[-32768, 32767, -32768]], np.int16))
    assert out.tolist() == [[32767, -32767, -32768]]
    np.testing.assert_array_equal(
        hal.apply(["+z", "-x", "+y"], np.array([[1.5, 2, 3]], np.float32)), [[3, -1.5, 2]]
    )


@pytest.mark.parametrize("relative", [["+x", "+y", "+z"], ["-y", "+x", "+z"], ["+z", "-y", "+x"]])
def test_detect_finds_the_relative_mapping(relative):
    sim = ecompass.simulate(
        "ned",
        n=600,
        seed=3,
        orientations="uniform",
        hard_iron_ut=(80, -40, 120),
        mag_noise_ut=0.3,
        accel_noise_g=0.005,
    )
    mag_raw = hal.apply(relative, sim.mag_ut, inverse=True)  # the magnetometer mounted turned
    result = hal.detect(sim.accel_g, mag_raw)
    assert result["mag"] == relative and result["determined"] and result["margin"] > 2


def test_detect_takes_a_calibration_in_any_form(tmp_path):
    # The truth (V, W = I) as a mapping and as a JSON file, like attitude().
    sim = ecompass.simulate(
        "ned", n=400, seed=5, orientations="uniform", hard_iron_ut=(30, -20, 50), mag_noise_ut=0.2
    )
    relative = ["-y", "+x", "+z"]
    mag_raw = hal.apply(relative, sim.mag_ut, inverse=True)
    v_raw = hal.apply(relative, np.array([[30.0, -20.0, 50.0]]), inverse=True)[0]
    truth = {"hard_iron_ut": v_raw.tolist(), "inv_soft_iron": np.eye(3).tolist()}
    path = tmp_path / "cal.json"
    path.write_text(json.dumps(truth))
    for cal in (truth, str(path)):
        result = hal.detect(sim.accel_g, mag_raw, calibration=cal)
        assert result["mag"] == relative and result["determined"]


def _write_poses(path, poses):
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    for p, v in poses.items():
        lines.append(p + "," + ",".join(str(float(x)) for x in v))
        lines.append(p + "," + ",".join(str(float(x) + 1) for x in v))  # repeated rows average
    path.write_text("\n".join(lines) + "\n")


def test_cli_solve_and_c_output(tmp_path, capsys):
    poses = pose_readings("android", ["+y", "-x", "+z"], ["-x", "-y", "+z"], 55.0, seed=4)
    path = tmp_path / "poses.csv"
    _write_poses(path, poses)
    assert main(["hal", "solve", "--frame", "android", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["accel"] == ["+y", "-x", "+z"] and out["mag"] == ["-x", "-y", "+z"]
    assert main(["hal", "solve", "--frame", "android", "--format", "c", str(path)]) == 0
    assert (
        "static const ec_hal_map EC_ACCEL_HAL = {{1, 0, 2}, {1, -1, 1}};" in capsys.readouterr().out
    )


def test_cli_detect(tmp_path, capsys):
    sim = ecompass.simulate(
        "ned",
        n=500,
        seed=5,
        orientations="uniform",
        hard_iron_ut=(50, 0, 0),
        mag_hal=["-y", "+x", "+z"],
        accel_hal=["+x", "+y", "+z"],
    )
    path = tmp_path / "log.csv"
    cols = sim.columns()
    names = [
        "accel_x_counts",
        "accel_y_counts",
        "accel_z_counts",
        "mag_x_counts",
        "mag_y_counts",
        "mag_z_counts",
    ]
    np.savetxt(
        path,
        np.column_stack([cols[n] for n in names]),
        fmt="%d",
        delimiter=",",
        header="accel_x,accel_y,accel_z,mag_x,mag_y,mag_z",
        comments="",
    )
    assert main(["hal", "detect", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["mag"] == ["-y", "+x", "+z"]


@pytest.mark.parametrize(
    "content, argv, fragment",
    [
        (
            "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\nx_down,1,0,0,1,0,0\n",
            ["--frame", "ned"],
            "missing pose 'x_up'",
        ),
        (
            "pose,accel_x,accel_y,accel_z,mag_x\nx_down,1,0,0,1\n",
            ["--frame", "ned"],
            "missing column 'mag_y'",
        ),
        (
            "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\nx_down,1,a,0,1,0,0\n",
            ["--frame", "ned"],
            "non-numeric",
        ),
        (
            "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\nsideways,1,0,0,1,0,0\n",
            ["--frame", "ned"],
            "unknown pose",
        ),
        (
            "pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z\nx_down,1,0,0,1,0,0\n",
            ["--frame", "enu"],
            "--frame",
        ),
    ],
)
def test_cli_bad_input(content, argv, fragment, tmp_path, capsys):
    path = tmp_path / "p.csv"
    path.write_text(content)
    assert main(["hal", "solve"] + argv + [str(path)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and fragment in err, err


def _pose_lines():
    """A six-pose file's lines, two rows a pose: the accelerometer with
    offset b and scale a (counts, 4096 per g, +1 g on the axis pointing
    down as in NED), the magnetometer as simulated; both mappings identity."""
    a, b = np.diag([1.03, 0.97, 1.02]), np.array([0.03, -0.03, 0.03])
    mag = pose_readings("ned", ["+x", "+y", "+z"], ["+x", "+y", "+z"], 60.0, seed=2)
    lines = ["pose,accel_x,accel_y,accel_z,mag_x,mag_y,mag_z"]
    for pose in hal.POSES:
        e = np.zeros(3)
        e["xyz".index(pose[0])] = 1.0 if pose.endswith("down") else -1.0
        row = np.r_[(a @ e + b) * 4096.0, mag[pose][3:]]
        lines += [pose + "," + ",".join(f"{v:.3f}" for v in row)] * 2
    return lines, a, b


def _assert_pose_file_solved(tmp_path, capsys, lines, command, offset_g):
    """The pose file of lines solved: identity mappings (hal) or the given
    accelerometer offset (accel)."""
    assert _run_pose_file(tmp_path, lines, command)[0] == 0
    out = json.loads(capsys.readouterr().out)
    if command == "hal":
        assert out["accel"] == ["+x", "+y", "+z"] and out["mag"] == ["+x", "+y", "+z"]
    else:
        np.testing.assert_allclose(out["offset_g"], offset_g, atol=1e-5)
    return out


def _run_pose_file(tmp_path, lines, command):
    """(exit status, path) of hal solve or calibrate --sensor accel on the lines."""
    path = tmp_path / "poses.csv"
    path.write_text("\n".join(lines) + "\n")
    argv = (
        ["hal", "solve", "--frame", "ned"]
        if command == "hal"
        else ["calibrate", "--sensor", "accel"]
    )
    return main(argv + [str(path)]), path


@pytest.mark.parametrize("command", ["hal", "accel"])
def test_six_pose_file_skips_comments_and_blank_lines(tmp_path, capsys, command):
    """As every log: '#' comments and blank lines are skipped (hal solve
    refused them as unknown poses, calibrate --sensor accel crashed)."""
    lines, a, b = _pose_lines()
    lines.insert(1, "# six poses, two rows each")
    lines.insert(4, "")
    lines[6] += "  # a note"
    out = _assert_pose_file_solved(tmp_path, capsys, lines, command, b)
    if command == "accel":
        np.testing.assert_allclose(np.diag(out["gain"]), 1 / np.diag(a), rtol=1e-5)


@pytest.mark.parametrize("command", ["hal", "accel"])
@pytest.mark.parametrize(
    "change, fragment",
    [
        (lambda L: L.insert(3, "sideways,1,2,3,4,5,6"), "line 4: unknown pose 'sideways'"),
        (lambda L: L.__setitem__(5, L[5].replace(",", ",x", 1)), "line 6: non-numeric value"),
        (lambda L: L.__delitem__(slice(11, 13)), "missing pose 'z_up'"),
        (lambda L: L.__setitem__(0, L[0].replace("accel_y", "acc_y")), "missing column 'accel_y'"),
    ],
    ids=["unknown_pose", "non_numeric", "missing_pose", "missing_column"],
)
def test_six_pose_file_refusals_are_the_same_for_both_readers(
    tmp_path, capsys, command, change, fragment
):
    lines, _, _ = _pose_lines()
    change(lines)
    code, path = _run_pose_file(tmp_path, lines, command)
    assert code == 2
    out, err = capsys.readouterr()
    assert out == "" and err == f"ecompass: error: {path}: {fragment}" + (
        f" (need {', '.join(hal.POSES)})\n"
        if "missing pose" in fragment
        else f" (expected {', '.join(hal.POSES)})\n"
        if "unknown" in fragment
        else "\n"
    )


def test_two_poses_that_read_the_same_are_refused():
    poses = pose_readings("ned", ["+x", "+y", "+z"], ["+x", "+y", "+z"], 60.0, seed=6)
    poses["y_up"] = poses["x_up"].copy()
    with pytest.raises(InputError, match="read the same"):
        hal.solve("ned", poses)


def test_simulate_hal_option_in_cli(capsys):
    assert main(["simulate", "--frame", "ned", "--n", "3", "--accel-hal", "-y,+x,+z"]) == 0
    assert main(["simulate", "--frame", "ned", "--n", "3", "--accel-hal", "+y,+y,+z"]) == 2
    assert "twice" in capsys.readouterr().err


def _negated(mapping, axes):
    """The mapping with the entries of product ``axes`` negated (written
    here from the definition: entry i gives product axis i)."""
    return [
        ("-" if m[0] == "+" else "+") + m[1] if "xyz"[i] in axes else m
        for i, m in enumerate(mapping)
    ]


def _swap_labels(poses, axis, cols=slice(0, 6)):
    down, up = poses[f"{axis}_down"].copy(), poses[f"{axis}_up"].copy()
    poses[f"{axis}_down"][cols], poses[f"{axis}_up"][cols] = up[cols], down[cols]


@pytest.mark.parametrize("swapped", "xyz")
def test_one_swapped_pair_names_every_candidate_pair_and_its_mappings(swapped, tmp_path, capsys):
    """Relabelling any one pair makes both mirrors proper: the refusal names
    all three pairs with the mappings each gives (the truth among them),
    says the six poses cannot tell them apart, exit 2, one line."""
    accel_map, mag_map = ["-y", "+x", "+z"], ["+z", "-y", "+x"]
    poses = pose_readings("ned", accel_map, mag_map, 60.0, seed=11)
    _swap_labels(poses, swapped)
    path = tmp_path / "poses.csv"
    _write_poses(path, poses)
    assert main(["hal", "solve", "--frame", "ned", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "cannot tell" in err, err
    for axis in "xyz":
        # relabelling `axis` undoes the swap of `swapped` in both sensors: the
        # truth with both entries negated (none when they are the same axis)
        flipped = {axis, swapped} if axis != swapped else set()
        want = (
            f"relabelling {axis}_down and {axis}_up gives accel "
            f"{','.join(_negated(accel_map, flipped))}, mag {','.join(_negated(mag_map, flipped))}"
        )
        assert want in err, (want, err)
    with pytest.raises(hal.SwappedLabels) as info:
        hal.solve("ned", poses)
    truth = [c for c in info.value.candidates if c["accel"] == accel_map and c["mag"] == mag_map]
    assert [c["axis"] for c in truth] == [swapped]


@pytest.mark.parametrize("sensor", ["accel", "mag"])
def test_one_sensor_swapped_pair_names_every_candidate_for_that_sensor(sensor, tmp_path, capsys):
    """One sensor a mirror one sign away from the other: every pair of that
    sensor is a candidate, its mapping each named."""
    same = ["+y", "-x", "+z"]
    poses = pose_readings("ned", same, same, 60.0, seed=12)
    _swap_labels(poses, "z", slice(0, 3) if sensor == "accel" else slice(3, 6))
    path = tmp_path / "poses.csv"
    _write_poses(path, poses)
    assert main(["hal", "solve", "--frame", "ned", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ecompass: error: {sensor}:") and "cannot tell" in err, err
    for axis in "xyz":
        flipped = {axis, "z"} if axis != "z" else set()
        assert (
            f"relabelling {axis}_down and {axis}_up gives {sensor} "
            f"{','.join(_negated(same, flipped))}"
        ) in err, err


def _to_sensor(mapping, product):
    """Sensor channels of product-axis readings: product i = sign_i *
    sensor[channel_i], so sensor[channel_i] = sign_i * product i."""
    out = np.empty_like(product)
    for i, m in enumerate(mapping):
        out[:, "xyz".index(m[1])] = product[:, i] * (1 if m[0] == "+" else -1)
    return out


def test_simulated_misaligned_board_reads_in_the_sensor_axes_in_every_column():
    kw = dict(
        n=300,
        seed=5,
        orientations="uniform",
        hard_iron_ut=(30, -20, 10),
        mag_noise_ut=0.3,
        accel_noise_g=0.003,
    )
    aligned = ecompass.simulate("ned", **kw)
    acc_map, mag_map = ["+z", "+x", "+y"], ["-y", "+x", "+z"]
    sim = ecompass.simulate("ned", accel_hal=acc_map, mag_hal=mag_map, **kw)
    np.testing.assert_array_equal(sim.accel_g, _to_sensor(acc_map, aligned.accel_g))
    np.testing.assert_array_equal(sim.mag_ut, _to_sensor(mag_map, aligned.mag_ut))
    np.testing.assert_array_equal(sim.accel_counts, _to_sensor(acc_map, aligned.accel_counts))
    np.testing.assert_array_equal(sim.mag_counts, _to_sensor(mag_map, aligned.mag_counts))
    for name in ("roll_deg", "pitch_deg", "yaw_deg", "heading_deg"):  # the device's
        np.testing.assert_array_equal(getattr(sim, name), getattr(aligned, name))


def test_simulate_mag_hal_csv_is_detected_and_undone_by_the_readers(tmp_path, capsys):
    """A simulated misaligned magnetometer: hal detect on the CSV as written
    names the mapping, and heading with the same --mag-hal gives the truth."""
    path = tmp_path / "mis.csv"
    assert (
        main(
            [
                "simulate",
                "--frame",
                "ned",
                "--n",
                "500",
                "--orientations",
                "uniform",
                "--seed",
                "3",
                "--mag-hal",
                "-y,+x,+z",
                "--mag-noise-ut",
                "0.3",
                "--accel-noise-g",
                "0.003",
                "-o",
                str(path),
            ]
        )
        == 0
    )
    capsys.readouterr()
    assert main(["hal", "detect", str(path)]) == 0
    assert json.loads(capsys.readouterr().out)["mag"] == ["-y", "+x", "+z"]
    main(["inspect", "--json", str(path)])  # its exit says whether the log is usable: not here
    assert json.loads(capsys.readouterr().out)["axes"]["mag"] == ["-y", "+x", "+z"]
    truth = np.genfromtxt(path, delimiter=",", names=True)["heading_deg"]
    for hal_args, close in (([], False), (["--mag-hal", "-y,+x,+z"], True)):
        out = tmp_path / "h.csv"
        assert main(["heading", "--frame", "ned", *hal_args, str(path), "-o", str(out)]) == 0
        got = np.genfromtxt(out, delimiter=",", names=True)["heading_deg"]
        err = np.abs((got - truth + 180) % 360 - 180)
        assert bool(np.percentile(err, 90) < 3.0) is close, np.percentile(err, 90)


SIX_POSE_MAPS = {
    "ned": (["+y", "-x", "+z"], ["-x", "-y", "+z"]),
    "android": (["-z", "+x", "-y"], ["+y", "+z", "+x"]),
    "win8": (["+x", "-z", "+y"], ["-z", "-y", "-x"]),
}


def _simulate_six_pose(path, frame, accel_map=None, mag_map=None, extra=()):
    argv = [
        "simulate",
        "--frame",
        frame,
        "--motion",
        "six-pose",
        "--hold-s",
        "2",
        "--duration-s",
        "20",
        "--odr-hz",
        "50",
        "--seed",
        "4",
        "--hard-iron-ut",
        "30,-20,40",
        "--mag-noise-ut",
        "0.3",
        "--accel-noise-g",
        "0.003",
        *extra,
        "-o",
        str(path),
    ]
    if accel_map:
        argv += ["--accel-hal", ",".join(accel_map), "--mag-hal", ",".join(mag_map)]
    assert main(argv) == 0


@pytest.mark.parametrize("frame", FRAMES)
@pytest.mark.parametrize("live", [False, True], ids=["file", "live"])
def test_simulated_six_pose_board_gives_back_its_mappings(frame, live, tmp_path, capsys):
    """simulate --motion six-pose, then hal solve (or hal solve --live on the
    same CSV, a board streaming the procedure): the mappings it was given."""
    accel_map, mag_map = SIX_POSE_MAPS[frame]
    assert hal.is_proper(accel_map) and hal.is_proper(mag_map)
    path = tmp_path / "six.csv"
    _simulate_six_pose(path, frame, accel_map, mag_map)
    header = path.read_text().split("\n", 1)[0].split(",")
    assert header[-1] == "pose"
    capsys.readouterr()
    assert main(["hal", "solve", "--frame", frame, *(["--live"] if live else []), str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["accel"] == accel_map and out["mag"] == mag_map


def test_six_pose_labels_name_the_axis_that_points_down():
    """The pose column, checked against the gravity the simulated
    accelerometer reads: +1 g (gravity-positive) on the axis pointing down."""
    from ecompass import motion

    for frame in FRAMES:
        tr = motion.trajectory("six-pose", frame=frame, duration_s=14, odr_hz=25, hold_s=1.0)
        sim = motion.simulate(tr, seed=1)
        held = sim.pose != ""
        assert set(sim.pose[held]) == set(hal.POSES)
        assert list(dict.fromkeys(sim.pose[held])) == list(hal.POSES)  # in the note's order
        down = 1.0 if frame != "android" else -1.0
        for pose in hal.POSES:
            a = "xyz".index(pose[0])
            want = down * (1 if pose.endswith("down") else -1)
            np.testing.assert_allclose(sim.accel_g[sim.pose == pose, a], want, atol=1e-5)
        # moving between poses: not labelled
        turning = np.flatnonzero(~held)
        assert turning.size >= 5 * 25 - 5


def test_calibrate_accel_reads_a_simulated_six_pose_csv(tmp_path, capsys):
    """The accelerometer's offset and scale from the simulated six poses:
    the bias and scale error it was given (gain = 1 / (1 + s))."""
    bias, scale = np.array([0.03, -0.02, 0.01]), np.array([0.02, -0.01, 0.015])
    path = tmp_path / "six.csv"
    _simulate_six_pose(
        path,
        "ned",
        extra=[
            "--accel-bias-g",
            ",".join(map(str, bias)),
            "--accel-scale-error",
            ",".join(map(str, scale)),
        ],
    )
    capsys.readouterr()
    assert main(["calibrate", "--sensor", "accel", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(out["offset_g"], bias, atol=1e-3)
    np.testing.assert_allclose(np.diag(out["gain"]), 1 / (1 + scale), atol=1e-3)


def test_cross_talk_without_a_pose_to_blame_reads_as_a_sentence():
    poses = pose_readings("ned", ["+x", "+y", "+z"], ["+x", "+y", "+z"], 60.0, seed=2)
    poses["x_up"][4] += 300.0  # the magnetometer's y changes with x's turn: cross-talk
    with pytest.raises(InputError) as info:
        hal.solve("ned", poses)
    assert str(info.value) == (
        "mag: the poses look wrong: other channels change too much between opposite poses"
    )


@pytest.mark.parametrize("command", ["hal", "accel"])
def test_six_pose_file_with_comments_before_the_header(tmp_path, capsys, command):
    lines, a, b = _pose_lines()
    lines[:0] = ["# six poses, recorded 2026-12-22", "", "# counts, 4096 per g"]
    _assert_pose_file_solved(tmp_path, capsys, lines, command, b)


@pytest.mark.parametrize("command", ["hal", "accel"])
def test_six_pose_file_with_an_unbalanced_quote_names_the_line_only(tmp_path, capsys, command):
    lines, _, _ = _pose_lines()
    lines[3] = '"' + lines[3]
    code, path = _run_pose_file(tmp_path, lines, command)
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and len(err.splitlines()) == 1, err
    assert err.startswith(f"ecompass: error: {path}: line 4: unknown pose"), err
    assert "z_up," not in err  # no later line's text


def test_six_pose_file_quoted_cells_are_read():
    from ecompass.poses import read_poses

    lines, _, _ = _pose_lines()
    quoted = [lines[0]] + ['"{}",{}'.format(*ln.split(",", 1)) for ln in lines[1:]]
    plain = read_poses("<p>", "\n".join(lines), ("accel", "mag"))[0]
    got = read_poses("<q>", "\n".join(quoted), ("accel", "mag"))[0]
    for pose in hal.POSES:
        np.testing.assert_array_equal(got[pose], plain[pose])
