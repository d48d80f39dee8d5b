"""heft.estimate against the C++ command line on the same logs (must-hold 1: equal to 1e-12), path
against arrays, heft.simulate against `heft simulate`, and errors as Python exceptions."""
import json
import math
import subprocess

import numpy as np
import pytest

import heft

TOL = 1e-12


def assert_same(a, b, where="result"):
    """Every number of two JSON trees equal to TOL relative (absolute below 1), every other leaf equal."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), "%s: keys differ: %s vs %s" % (where, sorted(a), sorted(b))
        for k in a:
            assert_same(a[k], b[k], "%s.%s" % (where, k))
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), "%s: lengths differ" % where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, "%s[%d]" % (where, i))
    elif isinstance(a, float) or isinstance(b, float):
        if a is None or b is None:
            assert a == b, "%s: %r vs %r" % (where, a, b)
        elif math.isnan(a) or math.isnan(b):
            assert math.isnan(a) and math.isnan(b), "%s: %r vs %r" % (where, a, b)
        else:
            assert abs(a - b) <= TOL * max(1.0, abs(a), abs(b)), "%s: %r vs %r (diff %g)" % (where, a, b, a - b)
    else:
        assert a == b, "%s: %r vs %r" % (where, a, b)


def max_rel_diff(a, b):
    if isinstance(a, dict):
        return max([max_rel_diff(a[k], b[k]) for k in a] or [0.0])
    if isinstance(a, list):
        return max([max_rel_diff(x, y) for x, y in zip(a, b)] or [0.0])
    if isinstance(a, float) and isinstance(b, float) and math.isfinite(a) and math.isfinite(b):
        return abs(a - b) / max(1.0, abs(a), abs(b))
    return 0.0


def cli_estimate(cli, log, tmp_path, args):
    out = tmp_path / "cli.json"
    subprocess.run([cli, "estimate", str(log), "-o", str(out), "-q"] + args, check=True, capture_output=True)
    return json.loads(out.read_text())


CASES = [
    # (log, CLI arguments, heft.estimate keywords)
    ("joint", ["--robot", "ur5e"], dict(robot="ur5e")),
    ("joint", ["--robot", "ur5e", "--method", "rls", "--forgetting", "0.999"], dict(robot="ur5e", method="rls", forgetting=0.999)),
    ("joint", ["--robot", "ur5e", "--method", "kf", "--process-noise", "1e-4,1e-5,1e-6"],
     dict(robot="ur5e", method="kf", q_mass=1e-4, q_first_moment=1e-5, q_inertia=1e-6)),
    ("joint", ["--robot", "ur5e", "--noise-force", "0.05", "--noise-torque", "0.0025", "--wrench-sign", "1"],
     dict(robot="ur5e", channel_sigma=[0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025])),
    ("sensor", [], dict()),
    ("sensor", ["--bias"], dict(bias=True)),
    ("sensor", ["--detect-changes"], dict(detect_changes=True)),
    ("sensor", ["--method", "rtls", "--noise-accel", "0.025", "--noise-gyro", "0.005", "--noise-angular-accel", "0.25"],
     dict(method="rtls", sigma_specific_force=0.025, sigma_angular_velocity=0.005, sigma_angular_acceleration=0.25)),
    ("imu", [], dict()),
    ("biased", ["--robot", "ur5e", "--bias"], dict(robot="ur5e", bias=True)),
]


@pytest.mark.parametrize("log,cli_args,kwargs", CASES, ids=["-".join([c[0]] + c[1]) for c in CASES])
def test_python_equals_cli(heft_cli, logs, tmp_path, log, cli_args, kwargs):
    path = logs[log]["path"]
    expected = cli_estimate(heft_cli, path, tmp_path, cli_args)
    from_path = heft.estimate(path, **kwargs)
    assert_same(from_path, expected, "path")
    # The same samples as arrays, through EstimationSession one sample at a time.
    arrays = heft.read_log(path, joint_count=6 if "robot" in kwargs else 0)
    from_arrays = heft.estimate(arrays, **kwargs)
    assert_same(from_arrays, expected, "arrays")
    print("%s %s: max relative difference path %.3g, arrays %.3g" % (
        log, " ".join(cli_args), max_rel_diff(from_path, expected), max_rel_diff(from_arrays, expected)))


def test_auto_cutoff_equals_cli(heft_cli, logs, tmp_path):
    """cutoff_hz="auto" is --cutoff auto, None heft estimate's default (auto where the log has its
    derivatives), "none" --cutoff none: the same results as the CLI's, from a path and from arrays."""
    path = logs["sensor"]["path"]
    arrays = heft.read_log(path)
    expected = cli_estimate(heft_cli, path, tmp_path, ["--cutoff", "auto"])
    assert "auto" in expected["filter"] and not expected["filter"]["auto"]["by_default"]
    assert_same(heft.estimate(path, cutoff_hz="auto"), expected, "path")
    assert_same(heft.estimate(arrays, cutoff_hz="auto"), expected, "arrays")
    default = cli_estimate(heft_cli, path, tmp_path, [])
    assert default["filter"]["applied"] and default["filter"]["auto"]["by_default"]
    assert_same(heft.estimate(path), default, "path")
    assert_same(heft.estimate(arrays), default, "arrays")
    unfiltered = cli_estimate(heft_cli, path, tmp_path, ["--cutoff", "none"])
    assert not unfiltered["filter"]["applied"] and "auto" not in unfiltered["filter"]
    assert_same(heft.estimate(path, cutoff_hz="none"), unfiltered, "path")
    assert_same(heft.estimate(arrays, cutoff_hz="none"), unfiltered, "arrays")


def test_keyword_arrays_and_a_g_columns(logs):
    """Keyword arrays, and a + g in place of the specific force, give the same estimate."""
    path = logs["sensor"]["path"]
    d = heft.read_log(path)
    expected = heft.estimate(path)
    got = heft.estimate(t=d["t"], wrench=d["wrench"], specific_force=d["specific_force"], w=d["w"], dw=d["dw"])
    assert_same(got, expected)
    g = np.tile([0.0, 0.0, -9.81], (len(d["t"]), 1))
    got_ag = heft.estimate(t=d["t"], wrench=d["wrench"], a=d["specific_force"] + g, g=g, w=d["w"], dw=d["dw"])
    # a − g reproduces s only to rounding of the addition: equal to 1e-12, not bit for bit.
    assert abs(got_ag["mass"] - expected["mass"]) < 1e-12 * expected["mass"]
    # Non-contiguous and float32 inputs are converted (copied) and still accepted.
    wrench_f = np.asfortranarray(d["wrench"])
    got_f = heft.estimate(t=d["t"], wrench=wrench_f, specific_force=d["specific_force"], w=d["w"], dw=d["dw"])
    assert_same(got_f, expected)


def test_estimate_recovers_truth(logs):
    r = heft.estimate(logs["joint"]["path"], robot=heft.robot_preset("ur5e"))
    truth = logs["joint"]["truth"]
    assert abs(r["mass"] - truth["mass"]) < 0.005 * truth["mass"]
    assert np.linalg.norm(np.subtract(r["com"], truth["com"])) < 1e-3
    rb = heft.estimate(logs["biased"]["path"], robot="ur5e", bias=True)
    np.testing.assert_allclose(rb["bias"]["force"], [0.3, -0.2, 0.1], atol=0.05)
    np.testing.assert_allclose(rb["bias"]["torque"], [0.01, 0.02, -0.015], atol=0.005)


def test_simulate_equals_cli(heft_cli, tmp_path):
    """heft.simulate writes the same log as `heft simulate` with the same arguments, byte for byte."""
    py_log, cli_log = tmp_path / "py.csv", tmp_path / "cli.csv"
    r = heft.simulate(py_log, "panda", "hammer", grasp=[0.01, 0.0, 0.12, 0.0, 0.0, 0.3], duration=1.0, rate=1000.0,
                      sensor="ati-mini45", seed=7, frame="sensor")
    subprocess.run([heft_cli, "simulate", "--robot", "panda", "--payload", "hammer", "--grasp", "0.01,0,0.12,0,0,0.3",
                    "--duration", "1", "--rate", "1000", "--sensor", "ati-mini45", "--seed", "7", "--frame", "sensor",
                    "-o", str(cli_log), "-q"], check=True, capture_output=True)
    assert py_log.read_bytes() == cli_log.read_bytes()
    assert r["rows"] == len(heft.read_log(py_log)["t"])


def test_errors_are_python_exceptions(tmp_path, logs):
    missing = tmp_path / "missing.csv"
    with pytest.raises(heft.LogFormatError, match="missing.csv"):
        heft.estimate(missing)
    with pytest.raises(RuntimeError):  # LogFormatError is a RuntimeError
        heft.read_log(missing)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,fx,fy,fz,tx,ty,tz,sx,sy,sz\n0,1,2,3,4,5,6,7,8,9\n")
    with pytest.raises(heft.LogFormatError, match=r"bad.csv.*\bwx\b"):
        heft.estimate(bad)
    with pytest.raises(ValueError, match="unknown estimation method 'lasso'"):
        heft.estimate(logs["sensor"]["path"], method="lasso")
    with pytest.raises(ValueError, match="forgetting must be in"):
        heft.estimate(logs["sensor"]["path"], method="rls", forgetting=1.5)
    with pytest.raises(ValueError, match="neither a preset"):
        heft.estimate(logs["joint"]["path"], robot="r2d2")
    d = heft.read_log(logs["sensor"]["path"])
    w = d["w"].copy()
    w[17, 1] = np.nan
    with pytest.raises(ValueError, match="array 'w' row 17: non-finite"):
        heft.estimate(t=d["t"], wrench=d["wrench"], specific_force=d["specific_force"], w=w)
    t = d["t"].copy()
    t[5] = t[4]
    with pytest.raises(ValueError, match="array 't' row 5: time does not increase"):
        heft.estimate(t=t, wrench=d["wrench"], specific_force=d["specific_force"], w=d["w"])
    with pytest.raises(ValueError, match="need robot"):
        j = heft.read_log(logs["joint"]["path"], joint_count=6)
        heft.estimate(j)
    with pytest.raises(TypeError, match="unexpected keyword argument 'accel'"):
        heft.estimate(t=d["t"], wrench=d["wrench"], accel=d["w"])
    with pytest.raises(TypeError, match="unknown array"):
        heft.estimate({"t": d["t"], "wrench": d["wrench"], "accel": d["w"]})
    with pytest.raises(ValueError, match="unknown"):
        heft.simulate(tmp_path / "x.csv", payload="no-such-tool")


def test_change_detection_python_equals_cli(heft_cli, tmp_path):
    """A payload swap half-way (two simulated logs end to end): the CLI, a path and arrays detect it
    alike and estimate the payload after it, through the same second pass."""
    common = dict(robot="ur5e", grasp=[0.0, 0.0, 0.15], duration=4.0, rate=500.0, sensor="nadeau-low", frame="sensor")
    heft.simulate(tmp_path / "a.csv", payload="hammer", seed=3, **common)
    second = heft.simulate(tmp_path / "b.csv", payload="adjustable wrench", seed=4, **common)
    a, b = heft.read_log(tmp_path / "a.csv"), heft.read_log(tmp_path / "b.csv")
    keys = ("t", "wrench", "specific_force", "w", "dw")
    joined = {k: np.concatenate([a[k], b[k] + (a["t"][-1] + 0.002 if k == "t" else 0.0)]) for k in keys}
    path = tmp_path / "swap.csv"
    columns = np.hstack([joined["t"][:, None], joined["wrench"], joined["specific_force"], joined["w"], joined["dw"]])
    np.savetxt(path, columns, fmt="%.17g", delimiter=",", comments="",
               header="t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz,dwx,dwy,dwz")
    expected = cli_estimate(heft_cli, path, tmp_path, ["--detect-changes"])
    assert len(expected["changes"]) == 1 and abs(expected["changes"][0]["t"] - 4.002) < 0.05
    assert abs(expected["mass"] - second["truth"]["mass"]) < 0.005 * second["truth"]["mass"]
    assert_same(heft.estimate(path, detect_changes=True), expected, "path")
    assert_same(heft.estimate(joined, detect_changes=True), expected, "arrays")


def test_diagnostics_are_in_the_result(logs):
    """`diagnostics` is always present, a list of dicts {code, severity, channels, message, remedy}:
    empty for a clean log, and the wrench_sign error naming --wrench-sign for the same log negated
    (arrays and path alike)."""
    path = logs["joint"]["path"]
    clean = heft.estimate(path, robot="ur5e")
    assert clean["diagnostics"] == []
    arrays = heft.read_log(path, joint_count=6)
    arrays["wrench"] = -arrays["wrench"]
    negated = heft.estimate(arrays, robot="ur5e")
    codes = [d["code"] for d in negated["diagnostics"]]
    assert "wrench_sign" in codes, negated["diagnostics"]
    d = negated["diagnostics"][codes.index("wrench_sign")]
    assert sorted(d) == ["channels", "code", "message", "remedy", "severity"]
    assert d["severity"] == "error"
    assert "--wrench-sign -1" in d["remedy"]
    assert isinstance(d["channels"], list)
    fixed = heft.estimate(arrays, robot="ur5e", wrench_sign=-1.0)
    assert [x for x in fixed["diagnostics"] if x["severity"] != "info"] == []


def test_bias_drift_equals_cli_and_estimates_the_drift(heft_cli, tmp_path):
    """bias_drift=True is --bias-drift: a log whose fz offset drifts 0.1 N/s (heft.simulate's
    sensor_drift, as --sensor-drift) raises offset_drift with bias=True alone; with bias_drift the
    result has bias_drift (the rate near the truth), no offset_drift, and equals the CLI's."""
    path = tmp_path / "drift.csv"
    sim = heft.simulate(path, robot="ur5e", payload="hammer", sensor="nadeau-low", trajectory="stop-and-go",
                        duration=20.0, sensor_bias=[1.0, 0.5, -0.8, 0.02, 0.01, -0.03],
                        sensor_drift=[0.0, 0.0, 0.1, 0.0, 0.0, 0.0])
    plain = heft.estimate(path, robot="ur5e", bias=True)
    assert "offset_drift" in [d["code"] for d in plain["diagnostics"]], plain["diagnostics"]
    assert "bias_drift" not in plain
    drift = heft.estimate(path, robot="ur5e", bias_drift=True)
    assert_same(drift, cli_estimate(heft_cli, path, tmp_path, ["--robot", "ur5e", "--bias-drift"]), "path")
    assert "offset_drift" not in [d["code"] for d in drift["diagnostics"]], drift["diagnostics"]
    rate, rate_std = drift["bias_drift"]["rate"]["force"][2], drift["bias_drift"]["std"]["force"][2]
    assert abs(rate - 0.1) <= 5 * rate_std + 1e-4, (rate, rate_std)
    mass = sim["truth"]["mass"]
    assert abs(drift["mass"] - mass) <= 0.005 * mass
    arrays = heft.read_log(path, joint_count=6)
    assert_same(heft.estimate(arrays, robot="ur5e", bias_drift=True), drift, "arrays")
    with pytest.raises(ValueError, match="--bias-drift applies to --method batch"):
        heft.estimate(path, robot="ur5e", bias_drift=True, method="rls")


def test_static_equals_cli(heft_cli, tmp_path):
    """static=True is --static: six poses held still, one row each (noise on the wrench), with
    offsets. heft detects the log as static poses by itself; static=True forces the path (detected:
    false) with the same estimate, equal to the CLI's --static, for a path and for arrays; mass and
    centre of mass come back."""
    rng = np.random.default_rng(4)
    m, c = 1.2, np.array([0.01, -0.02, 0.05])
    offsets = np.array([1.5, -2.0, 3.0, 0.05, -0.04, 0.08])
    directions = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, -0.6, -0.8], [-0.8, 0.6, 0], [0.6, 0, -0.8]], float)
    rows = []
    for k, u in enumerate(directions):
        s = 9.81 * u / np.linalg.norm(u)
        wrench = np.concatenate([m * s, np.cross(m * c, s)]) + offsets
        wrench += rng.normal(0.0, 1.0, 6) * np.array([0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025])
        rows.append([float(k)] + list(wrench) + list(s) + [0.0, 0.0, 0.0])
    path = tmp_path / "poses.csv"
    with open(path, "w") as f:
        f.write("t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n")
        for r in rows:
            f.write(",".join("%.17g" % v for v in r) + "\n")
    detected = heft.estimate(path, bias=True)
    assert detected["static_poses"]["detected"] is True
    forced = heft.estimate(path, bias=True, static=True)
    assert forced["static_poses"]["detected"] is False
    assert forced["static_poses"]["poses"] == 6
    assert abs(forced["mass"] - detected["mass"]) <= 1e-12 * m
    assert_same(forced, cli_estimate(heft_cli, path, tmp_path, ["--bias", "--static"]), "path")
    assert abs(forced["mass"] - m) <= 0.01 * m
    assert np.linalg.norm(np.array(forced["com"]) - c) <= 2e-3
    arrays = heft.read_log(path)
    assert_same(heft.estimate(arrays, bias=True, static=True), forced, "arrays")


def test_bounds_equals_cli_and_names_malformed_fields(heft_cli, logs, tmp_path):
    """bounds= is --bounds: the same result as the CLI's (the hammer 15 cm out along z, inside the
    box), its consistency margins present and positive; a malformed field is a ValueError naming it."""
    log = logs["sensor"]["path"]
    box = "box:-0.2,-0.2,-0.1,0.2,0.2,0.5"
    bounded = heft.estimate(log, bounds=box)
    assert_same(bounded, cli_estimate(heft_cli, log, tmp_path, ["--bounds", box]), "bounds")
    c = bounded["consistency"]
    assert c["bounds"].startswith("box:") and c["margin"] > 0 and c["bounds_margin"] > 0, c
    for spec, field in [("box:0,0,0,1,x,1", "ymax"), ("ellipsoid:0,0,0,1,0,1", "ay"), ("cube:1", "kind")]:
        with pytest.raises(ValueError, match="field '%s'" % field):
            heft.estimate(log, bounds=spec)


def test_shape_and_prior_equal_cli_and_name_malformed_files(heft_cli, logs, tmp_path):
    """shape= is --shape and prior= is --prior: the same results as the CLI's; a malformed file is a
    RuntimeError naming file, line and field; shape= with bounds= is a ValueError."""
    log = logs["sensor"]["path"]
    obj = tmp_path / "box.obj"
    lo, hi = (-0.2, -0.2, -0.1), (0.2, 0.2, 0.5)
    with open(obj, "w") as f:
        for i in range(8):
            f.write("v %g %g %g\n" % (hi[0] if i & 4 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 1 else lo[2]))
        f.write("f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n")
    shaped = heft.estimate(log, shape=obj)
    assert_same(shaped, cli_estimate(heft_cli, log, tmp_path, ["--shape", str(obj)]), "shape")
    p = shaped["consistency"]["prior"]
    assert p["weight_rule"] == "evidence" and p["weight"] > 0 and "closed mesh" in p["source"], p
    prior = tmp_path / "prior.json"
    prior.write_text('{\n  "mass": 0.5,\n  "com": [0, 0, 0.15],\n  "inertia_com": [1e-3, 0, 0, 1e-3, 0, 1e-3],\n'
                     '  "relative_std": 0.5\n}\n')
    with_prior = heft.estimate(log, prior=prior)
    assert_same(with_prior, cli_estimate(heft_cli, log, tmp_path, ["--prior", str(prior)]), "prior")
    assert with_prior["consistency"]["prior"]["weight"] == pytest.approx(4.0)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 x 0\n")
    with pytest.raises(RuntimeError, match=r"bad.obj:2: field 'v.y': not a number"):
        heft.estimate(log, shape=bad)
    bad_prior = tmp_path / "bad.json"
    bad_prior.write_text('{\n  "mass": 0.5,\n  "com": [0, 0, 0.15],\n  "inertia_com": [1e-3, 0, 0, 1e-3, 0, 1e-3],\n'
                         '  "relative_std": -1\n}\n')
    with pytest.raises(RuntimeError, match=r"bad.json:5: field 'relative_std': must be positive"):
        heft.estimate(log, prior=bad_prior)
    with pytest.raises(ValueError, match="not with --bounds"):
        heft.estimate(log, shape=obj, bounds="box:0,0,0,1,1,1")
