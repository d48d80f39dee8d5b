"""Inertial parameters, converters, the regressor and robot bindings against independent checks."""
import numpy as np
import pytest

import heft

RNG = np.random.default_rng(7)


def random_parameters():
    m = RNG.uniform(0.2, 4.0)
    c = RNG.uniform(-0.2, 0.2, 3)
    sides = RNG.uniform(0.05, 0.3, 3)  # a solid box, rotated: a physically possible inertia
    R, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    I = R @ np.diag(m / 12.0 * (sides @ sides - sides ** 2)) @ R.T
    return heft.InertialParameters.from_mass_com_inertia(m, c, I), m, c, I


def test_parameters_and_parallel_axis():
    p, m, c, I = random_parameters()
    assert p.mass == m
    np.testing.assert_allclose(p.com, c, rtol=1e-14)
    np.testing.assert_allclose(p.inertia_com, I, atol=1e-15)
    # Parallel-axis theorem, written out here: I_So = I_Cm + m (|c|² 1 − c cᵀ).
    np.testing.assert_allclose(p.inertia_origin, I + m * (c @ c * np.eye(3) - np.outer(c, c)), atol=1e-15)
    assert p.check_consistency()["consistent"]
    neg = heft.InertialParameters(-p.vector)
    report = neg.check_consistency()
    assert not report["consistent"] and "mass > 0" in report["failed"]
    assert heft.InertialParameters(np.asarray(p)) == p
    assert heft.inertial_parameter_names()[0] == "m"


def test_transformed_round_trip():
    p, *_ = random_parameters()
    R, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    if np.linalg.det(R) < 0:
        R[:, 0] = -R[:, 0]
    X = np.eye(4)
    X[:3, :3] = R
    X[:3, 3] = [0.1, -0.2, 0.3]
    Xinv = np.linalg.inv(X)
    Xinv[3] = [0, 0, 0, 1]
    back = p.transformed(X).transformed(Xinv)
    np.testing.assert_allclose(back.vector, p.vector, atol=1e-14)
    # The COM moves like a point.
    np.testing.assert_allclose(p.transformed(X).com, R @ p.com + X[:3, 3], atol=1e-14)
    with pytest.raises(ValueError, match="last row"):
        p.transformed(np.zeros((4, 4)))


def test_converters_round_trip():
    p, m, c, I = random_parameters()
    np.testing.assert_allclose(heft.from_pinocchio(heft.to_pinocchio(p)).vector, p.vector, rtol=0, atol=0)
    v = heft.to_pinocchio(p)
    assert v[6] == p.vector[7] and v[7] == p.vector[6]  # Iyy and Ixz swap places
    u = heft.to_urdf(p)
    np.testing.assert_allclose(u.xyz, c, rtol=1e-14)
    np.testing.assert_allclose(heft.from_urdf(u).vector, p.vector, rtol=1e-13, atol=1e-16)
    u2 = heft.parse_urdf_inertial_xml(heft.to_urdf_xml(u))
    np.testing.assert_allclose(heft.from_urdf(u2).vector, p.vector, rtol=1e-13, atol=1e-16)
    mj = heft.to_mujoco(p)
    np.testing.assert_allclose(mj.fullinertia, [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]], atol=1e-15)
    np.testing.assert_allclose(heft.from_mujoco(mj).vector, p.vector, rtol=1e-13, atol=1e-16)
    assert "fullinertia" in heft.to_mujoco_xml(mj)
    with pytest.raises(ValueError, match="mass"):
        heft.to_urdf(heft.InertialParameters())
    with pytest.raises(ValueError, match="ixx|attribute|inertia"):
        heft.parse_urdf_inertial_xml("<inertial><mass value='1'/></inertial>")
    with pytest.raises(ValueError, match="symmetric"):
        heft.InertialParameters.from_mass_com_inertia(1.0, [0, 0, 0], [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]])


def test_regressor_matches_newton_euler():
    """Y(s, ω, α)·φ equals the independent Newton-Euler forward model, row by row and vectorised."""
    p, m, c, I = random_parameters()
    payload = heft.RigidPayload(m, c, I)
    s = RNG.normal(size=(50, 3))
    w = RNG.normal(size=(50, 3))
    a = RNG.normal(size=(50, 3))
    Y = heft.regressor(s, w, a)
    assert Y.shape == (50, 6, 10)
    F = heft.payload_wrench(payload, s, w, a)
    np.testing.assert_allclose(Y @ p.vector, F, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(heft.regressor(s[3], w[3], a[3]), Y[3])
    Yb = heft.regressor(s, w, a, bias=True)
    np.testing.assert_array_equal(Yb[:, :, :10], Y)
    np.testing.assert_array_equal(Yb[:, :, 10:], np.broadcast_to(np.eye(6), (50, 6, 6)))
    with pytest.raises(ValueError, match=r"expected shape \(3,\) or \(n, 3\)"):
        heft.regressor(np.zeros((5, 4)), w[:5], a[:5])


def test_robot_kinematics_against_finite_differences():
    robot = heft.Robot("ur5e")
    assert robot.dof == 6 and robot.model.name
    q = RNG.uniform(-1, 1, 6)
    dq = RNG.uniform(-1, 1, 6)
    ddq = RNG.uniform(-1, 1, 6)
    X = robot.sensor_pose(q)
    J = robot.sensor_jacobian(q)
    h = 1e-6
    Xp = robot.sensor_pose(q + h * dq)
    Xm = robot.sensor_pose(q - h * dq)
    v_fd = (Xp[:3, 3] - Xm[:3, 3]) / (2 * h)
    np.testing.assert_allclose(J[:3] @ dq, v_fd, rtol=1e-7, atol=1e-8)
    motion = robot.sensor_motion(q, dq, ddq)
    R = X[:3, :3]
    np.testing.assert_allclose(R @ motion["w"], J[3:] @ dq, atol=1e-12)
    np.testing.assert_allclose(motion["g"], R.T @ robot.model.gravity, atol=1e-12)
    np.testing.assert_allclose(motion["specific_force"], motion["a"] - motion["g"], atol=1e-14)
    # Vectorised over rows.
    Q = np.stack([q, q + 0.1])
    mv = robot.sensor_motion(Q, np.stack([dq, dq]), np.stack([ddq, ddq]))
    np.testing.assert_allclose(mv["w"][0], motion["w"], atol=0)
    # Dynamics: τ = M q̈ + V + G, and forward dynamics inverts it.
    tau = robot.inverse_dynamics(q, dq, ddq)
    M = robot.mass_matrix(q)
    np.testing.assert_allclose(tau, M @ ddq + robot.velocity_torques(q, dq) + robot.gravity_torques(q), atol=1e-10)
    np.testing.assert_allclose(robot.forward_dynamics(q, dq, tau), ddq, atol=1e-9)
    F = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    Js = robot.sensor_jacobian(q, frame="sensor")
    np.testing.assert_allclose(robot.inverse_dynamics(q, dq, ddq, F) - tau, Js.T @ F, atol=1e-10)
    fk = robot.forward_kinematics(q)
    assert len(fk["links"]) == 6
    np.testing.assert_allclose(fk["sensor"], X, atol=0)
    with pytest.raises(ValueError, match="q: expected a 1-D array of 6 values"):
        robot.sensor_pose(np.zeros(7))
    with pytest.raises(ValueError, match="frame must be"):
        robot.sensor_jacobian(q, frame="tool")
    assert sorted(heft.robot_preset_names()) == heft.robot_preset_names()
    assert heft.robot_preset("panda").dof == 7
    with pytest.raises(ValueError, match="unknown robot preset 'r2d2'"):
        heft.robot_preset("r2d2")


def test_robot_yaml_error_is_a_robot_model_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ndh: standard\nlinks:\n  - {a: 0, alpha: 0, d: abc}\n")
    with pytest.raises(heft.RobotModelError, match=r"bad.yaml:4"):
        heft.load_robot_model(str(bad))


def test_parameter_vector_is_a_view():
    p, *_ = random_parameters()
    a, b = p.vector, p.vector
    assert np.shares_memory(a, b) and not a.flags.writeable
    q = heft.InertialParameters(a)  # the constructor copies
    assert not np.shares_memory(q.vector, a)
    np.testing.assert_array_equal(np.asarray(p), a)
    assert not np.shares_memory(np.asarray(p), a)  # __array__ gives a copy


def test_zero_copy_results(tmp_path):
    """read_log hands numpy the reader's buffers (no copy); the array's memory is owned by a capsule."""
    path = tmp_path / "log.csv"
    heft.simulate(path, "ur5e", "hammer", duration=0.5, rate=200.0, frame="sensor")
    d = heft.read_log(path)
    for key in ("t", "wrench", "specific_force", "w", "dw"):
        a = d[key]
        assert not a.flags.owndata and type(a.base).__name__ == "PyCapsule", key
        assert a.flags.c_contiguous and a.dtype == np.float64
    assert d["info"]["rows_read"] == len(d["t"]) == 101
    assert not np.shares_memory(d["t"], d["wrench"])


def test_version_matches_the_cli(heft_cli):
    import re
    import subprocess

    assert re.fullmatch(r"\d+\.\d+\.\d+", heft.__version__)
    out = subprocess.run([heft_cli, "--version"], capture_output=True, text=True, check=True).stdout
    assert out == "heft " + heft.__version__ + "\n"


def test_read_log_maps_foreign_columns(tmp_path):
    """read_log(columns=...) reads a foreign CSV as the CLI's --columns does; a bad map is a ValueError."""
    own = tmp_path / "own.csv"
    heft.simulate(own, "ur5e", "hammer", duration=0.2, rate=200.0, frame="sensor")
    lines = own.read_text().splitlines()
    names = lines[0].split(",")
    foreign = tmp_path / "foreign.csv"
    foreign.write_text("\n".join([",".join('"%s_raw"' % n for n in names)] + lines[1:]) + "\n")
    spec = ",".join("%s=%s_raw" % (n, n) for n in names)
    a, b = heft.read_log(own), heft.read_log(foreign, columns=spec)
    for key in ("t", "wrench", "specific_force", "w", "dw"):
        assert np.array_equal(a[key], b[key]), key
    with pytest.raises(ValueError, match="did you mean 'plotjuggler'"):
        heft.read_log(foreign, columns="plotjugler")
