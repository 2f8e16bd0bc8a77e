"""Navigation noise statistics (sd, latency, dropout rate), the current and tether laws,
and the mission runner's timeouts."""

import numpy as np
import pytest

from coralplan.sim.episode import PoolSim, run_episode
from coralplan.sim.manifest import build_manifest
from coralplan.sim.navigation import MocapNavigation, dropouts
from coralplan.sim.vehicle import GaussMarkovCurrent, Tether

from .simcfg import config


def _stream(params, seconds, seed=0, motion=None, dt=0.005):
    """Run the stream on a known true trajectory; (times, estimates, truths)."""
    nav = MocapNavigation(params, np.random.default_rng(seed))
    motion = motion or (lambda t: np.array([0.1 * t, 0.0, 1.0]))
    ts, est, true = [], [], []
    for k in range(int(seconds / dt)):
        t = k * dt
        if nav.due(t):
            nav.sample(t, motion(t), np.eye(3))
        e = nav.estimate(t, np.zeros(3))
        if e is not None:
            ts.append(t)
            est.append(e)
            true.append(motion(t))
    return nav, np.array(ts), est, np.array(true)


def test_position_noise_sd_matches_the_config():
    p = {**config()["sim"]["navigation"], "dropout_per_s": 0.0, "latency_s": 0.0}
    nav, _, _, _ = _stream(p, 30.0, motion=lambda t: np.zeros(3))
    pos = np.array([s[1] for s in nav.samples])
    assert pos.std(axis=0) == pytest.approx([p["pos_sd_m"]] * 3, rel=0.1)
    assert abs(pos.mean()) < 4 * p["pos_sd_m"] / np.sqrt(len(pos))
    # Rotation noise: the angle of the error rotation has the configured sd per axis.
    rots = np.array([s[2] for s in nav.samples])
    yaw_err = np.degrees(np.arctan2(rots[:, 1, 0], rots[:, 0, 0]))
    assert yaw_err.std() == pytest.approx(p["rot_sd_deg"], rel=0.1)


def test_latency_delays_the_estimate():
    lat = 0.04
    p = {**config()["sim"]["navigation"], "dropout_per_s": 0.0, "latency_s": lat, "pos_sd_m": 0.0,
         "rot_sd_deg": 0.0}  # fmt: skip
    period = 1.0 / p["rate_hz"]
    _, ts, est, true = _stream(p, 5.0)
    lag = np.array([t - e.pos[0] / 0.1 for t, e in zip(ts, est, strict=True)])[200:]
    # The estimate is the newest sample older than the latency: lag in [lat, lat + period).
    assert lag.min() >= lat - 1e-9 and lag.max() < lat + period + 1e-9
    vel = np.array([e.vel[0] for e in est])[-50:]
    assert vel == pytest.approx(0.1, rel=1e-6)  # filtered differences of a uniform motion


def test_dropout_rate_and_hold_last():
    p = {**config()["sim"]["navigation"], "dropout_per_s": 1.0, "dropout_s": [0.2, 0.2],
         "latency_s": 0.0, "pos_sd_m": 0.0}  # fmt: skip
    seconds = 200.0
    nav, ts, est, true = _stream(p, seconds)
    lost = np.array([not s[3] for s in nav.samples])
    # Bursts start at about 1/s and last 0.2 s: about 1 * 0.2 / (1 + 0.2) of the samples.
    assert lost.mean() == pytest.approx(0.2 / 1.2, abs=0.03)
    starts = np.flatnonzero(np.diff(lost.astype(int)) == 1)
    assert len(starts) / seconds == pytest.approx(1.0 / 1.2, rel=0.15)
    # During a burst the estimate holds the last received sample (the error grows to
    # the distance moved in a burst); between bursts it is one sample period behind.
    err = np.array([abs(e.pos[0] - x[0]) for e, x in zip(est, true, strict=True)])
    assert err.max() >= 0.1 * 0.2 * 0.95
    assert np.median(err) <= 0.1 / p["rate_hz"] + 1e-9
    # The batch law has the same burst structure.
    occ = dropouts(20000, 100.0, 1.0, (0.2, 0.2), np.random.default_rng(3))
    assert occ.mean() == pytest.approx(0.2, abs=0.04)


def test_gauss_markov_current_is_seeded_bounded_and_horizontal():
    p = {"mean_mps": [0.01, 0.0, 0.0], "mu_per_s": 0.05, "noise_amp_mps": 0.002, "limit_mps": 0.03}
    a = GaussMarkovCurrent(p, np.random.default_rng(5))
    b = GaussMarkovCurrent(p, np.random.default_rng(5))
    va = np.array([a.step(0.02) for _ in range(5000)])
    vb = np.array([b.step(0.02) for _ in range(5000)])
    assert (va == vb).all()
    assert (np.abs(va[:, :2] - p["mean_mps"][:2]) <= p["limit_mps"] + 1e-12).all()
    assert (va[:, 2] == 0).all() and va[:, :2].std() > 0


def test_tether_pull_and_cross_flow_drag():
    p = {"enabled": True, "anchor_m": [0.0, 0.0, 2.0], "pull_n": 1.0, "diameter_m": 0.0076,
         "drag_coefficient": 2.0}  # fmt: skip
    teth = Tether(p)
    f = teth.force(np.array([3.0, 0.0, 2.0]), np.zeros(3))
    np.testing.assert_allclose(f, [-1.0, 0.0, 0.0])  # pull towards the anchor
    # Moving along the cable: no cross-flow drag; across it: half the cable's drag.
    assert np.allclose(teth.force(np.array([3.0, 0, 2]), np.array([0.2, 0, 0])), [-1, 0, 0])
    f = teth.force(np.array([3.0, 0, 2]), np.array([0, 0.2, 0]))
    expected = 0.5 * (0.5 * 1000 * 2.0 * 0.0076 * 3.0) * 0.2**2
    assert f[1] == pytest.approx(-expected)


def _plan(primitive):
    return dict(raw_text="", primitive=primitive, view=None, priority=None, task_type=None,
                accepted=True, n_fields=3, executable=True)  # fmt: skip


@pytest.mark.parametrize(("primitive", "budgets", "segment"), [
    ("patch", {"budget_factor": 0.05, "budget_margin_s": 0.2}, "approach"),
    ("orbit", {"budget_factor": 0.3, "budget_margin_s": 3.0}, "orbit"),
])  # fmt: skip
def test_mission_times_out_and_logs_it(primitive, budgets, segment):
    sim = config(ci=True, mission=budgets)["sim"]
    row = build_manifest(sim).set_index("episode_id", drop=False).loc["T1-clear-ambient-orbit"]
    pool = PoolSim(sim)
    try:
        df, meta = run_episode(pool, row.to_dict(), _plan(primitive), "fake")
    finally:
        pool.close()
    assert meta["termination"] == "timeout"
    seg = {s["segment"]: s for s in meta["segments"]}
    assert seg[segment]["status"] == "timeout"
    t_nom = meta["t_primitive_nominal_s"]
    if segment != "approach":
        t_nom = meta["nominal_duration_s"] - t_nom
    budget = budgets["budget_factor"] * t_nom + budgets["budget_margin_s"]
    assert seg[segment]["budget_s"] == pytest.approx(budget)
    start = seg[segment]["t_start_s"]
    assert seg[segment]["t_end_s"] - start == pytest.approx(budget, abs=0.05)
    assert meta["t_end_s"] == pytest.approx(start + budget, abs=0.05)
    if segment == "approach":
        assert seg[primitive]["status"] == "not_started" and meta["t_primitive_s"] is None
        assert not df["post_transient"].any()  # nothing achieved, nothing scored
    assert df["t"].max() <= meta["t_end_s"] + 1e-9


def test_a_lagging_vehicle_takes_longer_than_the_nominal_path():
    """Progress-driven references: a plant with three times the damping its controller
    expects lags, so its reference waits and the primitive completes later."""
    base = config(ci=True)["sim"]
    row = build_manifest(base).set_index("episode_id", drop=False).loc["T1-clear-ambient-survey"]
    out = {}
    heavy = [3 * v for v in base["vehicle"]["damping_quadratic"]]
    for name, over in (("nominal", {}), ("slow", {"vehicle": {"damping_quadratic": heavy}})):
        sim = config(ci=True, **over)["sim"]
        pool = PoolSim(sim)
        try:
            _, meta = run_episode(pool, row.to_dict(), _plan("survey"), "fake")
        finally:
            pool.close()
        out[name] = meta
    assert out["slow"]["termination"] == out["nominal"]["termination"] == "completed"
    assert out["slow"]["t_end_s"] > out["nominal"]["t_end_s"]
    assert out["nominal"]["t_end_s"] >= out["nominal"]["nominal_duration_s"]
