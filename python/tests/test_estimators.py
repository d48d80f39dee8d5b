"""The four estimator classes: fit on whole arrays, partial_fit in blocks and update per sample agree;
noise-free data give back the payload (the wrench from the Newton-Euler forward model, not from the
regressor); rejected samples leave the state alone; results without copies where documented."""
import numpy as np
import pytest

import heft

RNG = np.random.default_rng(20261213)


def random_payload():
    m = RNG.uniform(0.5, 3.0)
    c = RNG.uniform(-0.1, 0.1, 3)
    sides = RNG.uniform(0.06, 0.25, 3)
    I = m / 12.0 * np.diag([sides[1] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[1] ** 2])
    q, _ = np.linalg.qr(RNG.normal(size=(3, 3)))
    return heft.RigidPayload(m, c, q @ I @ q.T)


def random_motion(n):
    s = RNG.normal(scale=3.0, size=(n, 3)) + [0.0, 0.0, 9.81]
    w = RNG.normal(scale=1.5, size=(n, 3))
    alpha = RNG.normal(scale=4.0, size=(n, 3))
    return s, w, alpha


def make_data(n, bias, noise=0.0):
    payload = random_payload()
    s, w, alpha = random_motion(n)
    F = heft.payload_wrench(payload, s, w, alpha)
    b = np.array([0.4, -0.3, 0.2, 0.02, -0.01, 0.03]) if bias else np.zeros(6)
    F = F + b + noise * RNG.normal(size=F.shape) * [1, 1, 1, 0.05, 0.05, 0.05]
    Y = heft.regressor(s, w, alpha, bias=bias)
    truth = np.concatenate([payload.parameters().vector, b[:6]]) if bias else payload.parameters().vector
    return Y, F, truth


def make(cls, bias, **kw):
    return cls(bias, **kw)


ESTIMATORS = [
    (heft.BatchLeastSquares, {}),
    (heft.RecursiveLeastSquares, {}),
    (heft.RecursiveLeastSquares, {"forgetting": 0.995}),
    (heft.RecursiveTotalLeastSquares, {"sigma_specific_force": 0.02, "sigma_angular_velocity": 0.005,
                                       "sigma_angular_acceleration": 0.1}),
    (heft.ParameterKalmanFilter, {"q_mass": 1e-3, "q_inertia": 1e-5}),
]
IDS = ["batch", "rls", "rls-forgetting", "rtls", "kf"]


def feed_kwargs(cls, t):
    return {"t": t} if cls is heft.ParameterKalmanFilter else {}


@pytest.mark.parametrize("bias", [False, True], ids=["10", "16"])
@pytest.mark.parametrize("cls,kw", ESTIMATORS, ids=IDS)
def test_fit_partial_fit_update_agree(cls, kw, bias):
    Y, F, _ = make_data(600, bias, noise=0.05)
    t = np.arange(len(F)) * 1e-3
    whole = make(cls, bias, **kw).fit(Y, F, **feed_kwargs(cls, t))
    blocks = make(cls, bias, **kw)
    for start in range(0, len(F), 137):  # uneven blocks
        blocks.partial_fit(Y[start:start + 137], F[start:start + 137], **feed_kwargs(cls, t[start:start + 137]))
    single = make(cls, bias, **kw)
    for k in range(len(F)):
        if cls is heft.ParameterKalmanFilter:
            assert single.update(Y[k], F[k], dt=0.0 if k == 0 else t[k] - t[k - 1]) == "ok"
        elif cls is heft.BatchLeastSquares:
            single.partial_fit(Y[k], F[k])
        else:
            assert single.update(Y[k], F[k]) == "ok"
    for other in (blocks, single):
        assert other.samples_used_ == whole.samples_used_ == len(F)
        # The same operations in the same order: equal to rounding of t[k] - t[k-1] at most.
        np.testing.assert_allclose(other.theta_, whole.theta_, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(other.covariance_, whole.covariance_, rtol=1e-10, atol=1e-20)
    assert whole.theta_.shape == (16 if bias else 10,)
    assert whole.covariance_.shape == (whole.n_params_, whole.n_params_)
    # fit starts afresh.
    whole.fit(Y[:300], F[:300], **feed_kwargs(cls, t[:300]))
    assert whole.samples_used_ == 300


@pytest.mark.parametrize("bias", [False, True], ids=["10", "16"])
@pytest.mark.parametrize("cls,kw", ESTIMATORS, ids=IDS)
def test_noise_free_data_give_the_payload(cls, kw, bias):
    Y, F, truth = make_data(400, bias)
    est = make(cls, bias, **kw).fit(Y, F, **feed_kwargs(cls, np.arange(len(F)) * 1e-3))
    err = np.abs(est.theta_ - truth).max()
    # Recursive estimators carry the prior (p0 = 1e4): a relative pull of ~1e-4/Σ y²/σ², far below 1e-7.
    assert err < 1e-7, err
    np.testing.assert_allclose(est.parameters_.vector, truth[:10], atol=1e-7)
    if bias:
        np.testing.assert_allclose(est.bias_, truth[10:], atol=1e-7)
    else:
        assert est.bias_ is None
    np.testing.assert_allclose(est.predict(Y), F, atol=1e-6)


def test_batch_reports_excitation_and_residuals():
    Y, F, _ = make_data(500, False, noise=0.05)
    b = heft.BatchLeastSquares().fit(Y, F)
    assert b.rank_ == 10 and b.excitation_["full_rank"]
    assert 1.0 <= b.condition_number_ < 1e3
    # Noise 0.05 N and 0.0025 N m per channel: the re-weighting finds it.
    np.testing.assert_allclose(b.channel_sigma_, [0.05] * 3 + [0.0025] * 3, rtol=0.15)
    with pytest.raises(RuntimeError, match="no samples"):
        heft.BatchLeastSquares().theta_


def test_rejected_sample_leaves_state_unchanged():
    Y, F, _ = make_data(50, False, noise=0.05)
    rls = heft.RecursiveLeastSquares().fit(Y, F)
    before = rls.theta_.copy()
    bad = F[0].copy()
    bad[2] = np.nan
    assert rls.update(Y[0], bad) == "non-finite wrench (NaN or Inf)"
    Yb = Y[0].copy()
    Yb[0, 0] = 1e9
    assert rls.update(Yb, F[0]) == "regressor entry out of range"
    assert rls.samples_rejected_ == 2 and rls.samples_used_ == 50
    np.testing.assert_array_equal(rls.theta_, before)
    batch = heft.BatchLeastSquares()
    Fn = F.copy()
    Fn[7, 0] = np.inf
    batch.fit(Y, Fn)
    assert batch.samples_rejected_ == 1 and batch.samples_used_ == 49


def test_converted_inputs_give_the_same_result():
    """C-contiguous float64 is read in place; other layouts and dtypes are converted first."""
    Y, F, _ = make_data(100, False, noise=0.05)
    a = heft.RecursiveLeastSquares().fit(Y, F).theta_
    Yf = np.asfortranarray(Y)
    b = heft.RecursiveLeastSquares().fit(Yf, F[:, :][::1]).theta_
    np.testing.assert_array_equal(a, b)
    F2 = np.empty((100, 12))
    F2[:, ::2] = F
    c = heft.RecursiveLeastSquares().fit(Y, F2[:, ::2]).theta_  # a strided view
    np.testing.assert_array_equal(a, c)


def test_option_errors_carry_the_cpp_message():
    with pytest.raises(ValueError, match="forgetting"):
        heft.RecursiveLeastSquares(forgetting=0.0)
    with pytest.raises(ValueError, match="sigma"):
        heft.BatchLeastSquares(channel_sigma=[0.1, 0.1, -1, 0.01, 0.01, 0.01])
    with pytest.raises(ValueError, match="iterations"):
        heft.RecursiveTotalLeastSquares(iterations=0)
    with pytest.raises(ValueError, match="exponential or directional"):
        heft.RecursiveLeastSquares(forgetting=0.99, forgetting_mode="bounded")
    with pytest.raises(ValueError, match=r"expected Y of shape \(n, 6, 10\)"):
        heft.RecursiveLeastSquares().fit(np.zeros((5, 6, 16)), np.zeros((5, 6)))
    with pytest.raises(ValueError, match="t applies to the Kalman filter only"):
        heft.RecursiveLeastSquares().fit(np.zeros((5, 6, 10)), np.zeros((5, 6)), t=np.arange(5.0))


def test_directional_forgetting_fits_like_exponential_on_rich_motion():
    """Both modes recover the payload from exciting motion (the still-period difference is tested in C++)."""
    Y, F, truth = make_data(2000, False, noise=0.0)
    for mode in ("exponential", "directional"):
        rls = heft.RecursiveLeastSquares(forgetting=0.995, forgetting_mode=mode).fit(Y, F)
        np.testing.assert_allclose(rls.theta_, truth, atol=1e-6)


def test_kalman_filter_tracks_a_changing_mass():
    """With process noise on the mass, the filter follows a mass step that RLS averages away."""
    payload = random_payload()
    s, w, alpha = random_motion(4000)
    F = heft.payload_wrench(payload, s, w, alpha)
    heavier = heft.RigidPayload(payload.mass + 0.5, payload.com, payload.inertia_com)
    F[2000:] = heft.payload_wrench(heavier, s[2000:], w[2000:], alpha[2000:])
    F += RNG.normal(size=F.shape) * [0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025]
    Y = heft.regressor(s, w, alpha)
    t = np.arange(4000) * 1e-3
    kf = heft.ParameterKalmanFilter(q_mass=0.5, q_first_moment=0.05, q_inertia=0.005).fit(Y, F, t=t)
    rls = heft.RecursiveLeastSquares().fit(Y, F)
    assert abs(kf.theta_[0] - heavier.mass) < 0.01
    assert abs(rls.theta_[0] - heavier.mass) > 0.1
