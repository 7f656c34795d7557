"""The T2NFS learner alone, against the appendix's invariants
(docs/deviations.md, 'The learning rules' invariants')
and an independent implementation of its structure (19)-(25)."""

import numpy as np
import pytest
import control as ct
from scipy.integrate import quad

import flc_blocks as fb
from flc_blocks.t2nfs import default_centres

ALPHA, DELTA = 0.03, 0.05
I, J = 3, 2


def normalized_firing(r1, s1, r2, s2):
    """(19)-(25) written again: w_ij = exp(-(r1_i/s1_i)^2 - (r2_j/s2_j)^2)."""
    w = np.exp(-(r1 / s1)[:, None] ** 2 - (r2 / s2)[None, :] ** 2)
    return w / w.sum()


def unpack(x, type2):
    """Split a learner state into its named parts, using the state labels."""
    n = 2 if type2 else 1
    parts, k = {}, 0
    for name, size in (("r1", n * I), ("r2", n * J), ("s1", n * I),
                       ("s2", n * J), ("f", I * J)):
        parts[name] = x[k:k + size].reshape(n, -1) if name != "f" \
            else x[k:k + size].reshape(I, J)
        k += size
    parts["q"] = x[k] if type2 else None
    return parts


def S(t):
    """The learning error used to drive the learner: changes sign."""
    return 0.08 * np.sin(2.0 * t) + 0.02


def drive(learner, T):
    """Inputs that keep every guard inactive: xi small and smooth, s changing
    sign (so sgn(s) takes both signs), far from the singular points."""
    xi1 = 0.2 * np.sin(0.7 * T)
    xi2 = 0.1 * np.cos(1.3 * T)
    s = S(T)
    x0 = fb.initial_state(learner, 0.0, 0.0)
    resp = ct.input_output_response(
        learner, T, [xi1, xi2, s], x0,
        solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-12})
    return resp, s


def make(type2, learn_q=True, **initial):
    """The T2NFS with random consequents and the initial values given."""
    rng = np.random.default_rng(1)
    return fb.t2nfs(n_mf=(I, J), type2=type2, learn_q=learn_q,
                    initial={"consequents": rng.uniform(-10, 10, (I, J))}
                    | initial, params={"alpha": ALPHA})


@pytest.mark.parametrize("type2, rate", [(True, 2.0), (False, 1.0)])
def test_appendix_invariants(type2, rate):
    """Normalized firing strengths constant; tau_n' = -rate alpha sgn(s),
    rate 2 for type 2 and 1 for type 1.  Tolerance 1e-7: the ODE is solved to
    rtol 1e-10 and the integral of sgn(s) by adaptive quadrature."""
    T = np.linspace(0.0, 10.0, 10001)
    resp, s = drive(make(type2), T)
    assert np.all(resp.outputs["guard"] == 0), "a guard acted"
    first = unpack(resp.states[:, 0], type2)
    for k in range(resp.states.shape[1]):
        now = unpack(resp.states[:, k], type2)
        for st in range(2 if type2 else 1):
            np.testing.assert_allclose(
                normalized_firing(now["r1"][st], now["s1"][st],
                                  now["r2"][st], now["s2"][st]),
                normalized_firing(first["r1"][st], first["s1"][st],
                                  first["r2"][st], first["s2"][st]),
                atol=1e-7)
    # the integral of sgn(s(t)) by adaptive quadrature, every 0.1 s
    def sg(t):
        st = S(t)
        return st / (abs(st) + DELTA)
    every = T[::100]
    integral = np.concatenate([[0.0], np.cumsum(
        [quad(sg, a, b, epsabs=1e-13)[0] for a, b in zip(every, every[1:])])])
    expected = resp.outputs["tau_n"][0] - rate * ALPHA * integral
    np.testing.assert_allclose(resp.outputs["tau_n"][::100], expected,
                               atol=1e-7)
    if type2:   # q moves: (34) does its share
        assert np.ptp(resp.outputs["q"]) > 1e-3


def test_output_matches_structure():
    """tau_n = q sum f W_lower + (1 - q) sum f W_upper, (24), at t = 0 with
    distinct lower and upper spreads."""
    nf = make(True)
    x = fb.initial_state(nf, 0.0, 0.0)
    p = unpack(x, True)
    Wl = normalized_firing(p["r1"][0], p["s1"][0], p["r2"][0], p["s2"][0])
    Wu = normalized_firing(p["r1"][1], p["s1"][1], p["r2"][1], p["s2"][1])
    tau = nf.output(0, x, [0.0, 0.0, 0.0])[0]
    assert tau == pytest.approx(0.5 * np.sum(p["f"] * Wl)
                                + 0.5 * np.sum(p["f"] * Wu), rel=1e-13)
    assert not np.allclose(Wl, Wu)


def test_type2_with_equal_sets_and_fixed_q_is_type1():
    """Lower = upper spreads and q held: the type-2 learner is the type-1."""
    T = np.linspace(0.0, 10.0, 1001)
    c = (default_centres(I), default_centres(J))
    sig = (np.full(I, 0.9), np.full(J, 0.7))
    t2 = make(True, learn_q=False, centres=c, sigma_upper=sig,
              sigma_lower=sig)
    t1 = make(False, centres=c, sigma_upper=sig)
    r2, _ = drive(t2, T)
    r1, _ = drive(t1, T)
    np.testing.assert_allclose(r2.outputs["tau_n"], r1.outputs["tau_n"],
                               atol=1e-9)
    np.testing.assert_array_equal(r2.outputs["q"], 0.5)


def test_guards_are_counted():
    """At F = 0 the q rule (34) divides by D = 0: its guard acts and is
    counted; the spreads stay in their bounds when r nears zero."""
    nf = fb.t2nfs(n_mf=(I, J), params={"alpha": ALPHA})
    x0 = fb.initial_state(nf, 0.0, 0.0)
    assert nf.output(0, x0, [0.0, 0.0, 0.1])[2] >= 1
    T = np.linspace(0.0, 20.0, 2001)
    # a large constant xi1 drives r1 = xi1 - c through zero for one MF
    resp = ct.input_output_response(
        nf, T, [5.0 * np.ones_like(T), 0 * T, -np.ones_like(T)], x0)
    assert resp.outputs["guard_time"][-1] > 0
    # The projection acts on the rate, so a state may pass a bound by what
    # one integration step moves it (the memberships use the clipped spread);
    # it stays positive, as (19)-(22) require, and once past sigma_max = 10
    # it is frozen (the rate pushes outward here all along).
    sig = resp.states[2 * (I + J):4 * (I + J)]
    assert sig.min() > 0
    late = T >= 15.0
    for row in sig[sig[:, -1] > 10.0]:
        assert np.ptp(row[late]) == 0.0
    assert np.ptp(resp.outputs["guard"]) > 0
    assert np.all(np.isfinite(resp.states))


def test_sgn_is_eq_56():
    assert fb.sgn(0.05) == pytest.approx(0.5)
    assert fb.sgn(-1.0, 0.0) == -1.0


@pytest.mark.parametrize("kwargs, error, name", [
    ({"params": {"alpha": 0.0}}, ValueError, "alpha"),
    ({"n_mf": (0, 3)}, ValueError, "n_mf"),
    ({"n_mf": 3}, (TypeError, ValueError), "n_mf"),
    ({"initial": {"q0": 1.5}}, ValueError, "q0"),
    ({"guards": {"sigma_bounds": (1.0, 0.5)}}, ValueError, "sigma_bounds"),
    ({"initial": {"centres": ([0, 1], [0, 1, 2])}}, ValueError, "centres"),
    ({"initial": {"sigma_upper": ([20.0] * 3, [1.0] * 3)}}, ValueError,
     "sigma_upper"),
    ({"initial": {"consequents": np.zeros((2, 2))}}, ValueError,
     "consequents"),
    ({"params": {"sgn_delta": -1.0}}, ValueError, "sgn_delta"),
    ({"params": {"sgn_delta": "0.05"}}, TypeError, "sgn_delta"),
    ({"initial": {"sigma_bounds": (0.1, 1.0)}}, ValueError, "initial"),
    ({"guards": {"q0": 0.5}}, ValueError, "guards"),
    ({"initial": [0.5]}, TypeError, "initial"),
])
def test_bad_learner_parameters(kwargs, error, name):
    with pytest.raises(error, match=name):
        fb.t2nfs(**kwargs)
