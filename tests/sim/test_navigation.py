"""Navigation noise statistics (sd, latency, dropout rate), the pose-dependent mocap
occlusion, the current and tether laws, and the mission runner's timeouts."""

import numpy as np
import pytest

from coralplan.sim.episode import PoolSim, run_episode
from coralplan.sim.manifest import build_manifest
from coralplan.sim.navigation import MarkerOcclusion, MocapNavigation, dropouts, rotvec_to_mat
from coralplan.sim.scene import colony_spheres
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


def _roll(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def test_marker_tree_is_tracked_level_and_lost_when_it_faces_away():
    sim = config()["sim"]
    occ = MarkerOcclusion(sim["navigation"], colony_spheres(sim))
    for xy in ((0.0, 0.0), (-2.6, -1.0), (3.0, 0.2)):  # level, at working height
        assert occ.tracked(np.array([*xy, 0.5]), np.eye(3))
    pos = np.array([0.0, 0.0, 0.5])
    assert occ.seen(pos, np.eye(3)).all()
    # Rolled 75 deg (the tree leans to -y), the cameras on the +y wall fall out of
    # its cone; those on the -y wall still see it.
    seen = occ.seen(pos, _roll(np.radians(75)))
    cams = np.asarray(sim["navigation"]["cameras_m"])
    assert not seen[:, cams[:, 1] > 0].any() and seen[:, cams[:, 1] < 0].all()
    # Upside down, the two cameras steeply above (the wall middles, 29 deg up) are lost;
    # with a hemisphere cone every camera is, and the body is not tracked.
    near = np.abs(cams[:, 0]) < 1e-9
    seen = occ.seen(pos, _roll(np.pi))
    assert not seen[:, near].any() and seen[:, ~near].all()
    hemisphere = MarkerOcclusion({**sim["navigation"], "marker_cone_deg": 90.0})
    assert not hemisphere.seen(pos, _roll(np.pi)).any()
    assert not hemisphere.tracked(pos, _roll(np.pi))


def test_a_colony_between_the_cameras_and_the_tree_hides_it():
    params = {"cameras_m": [[3.0, 0.0, 0.5], [3.0, 0.5, 0.5], [-3.0, 0.0, 0.5]],
              "marker_tree_m": [[0.05, 0, 0.1], [-0.05, 0.05, 0.1], [0, -0.05, 0.12]],
              "marker_cone_deg": 110.0, "min_cameras_per_marker": 2, "min_markers": 3}  # fmt: skip
    pos = np.array([0.0, 0.0, 0.4])
    assert MarkerOcclusion(params).tracked(pos, np.eye(3))
    # A colony's bounding sphere on the +x sight lines: one camera left per marker.
    blocked = MarkerOcclusion(params, [(np.array([1.5, 0.2, 0.5]), 0.4)])
    assert blocked.seen(pos, np.eye(3)).sum(axis=1).tolist() == [1, 1, 1]
    assert not blocked.tracked(pos, np.eye(3))
    # Beside the sight lines it hides nothing.
    assert MarkerOcclusion(params, [(np.array([1.5, 2.0, 0.5]), 0.4)]).tracked(pos, np.eye(3))


def test_the_tracking_shortcut_agrees_with_the_full_line_of_sight_test():
    sim = config()["sim"]
    occ = MarkerOcclusion(sim["navigation"], colony_spheres(sim))
    rng = np.random.default_rng(0)
    for _ in range(2000):
        pos = rng.uniform([-5, -3, 0], [5, 3, 2])
        axis = rng.standard_normal(3)
        rot = rotvec_to_mat((axis / np.linalg.norm(axis) * rng.uniform(0, 1.2))[None])[0]
        full = np.count_nonzero(np.count_nonzero(occ.seen(pos, rot), axis=1) >= 2) >= 3
        assert occ.tracked(pos, rot) == full


def test_untracked_poses_are_lost_from_the_stream():
    """A stream with no random dropouts loses exactly the samples whose pose hides the
    tree (here: while the vehicle is rolled past the cone), and holds the last one."""
    sim = config()["sim"]
    p = {**sim["navigation"], "dropout_per_s": 0.0, "latency_s": 0.0, "pos_sd_m": 0.0,
         "rot_sd_deg": 0.0, "marker_cone_deg": 90.0}  # fmt: skip
    nav = MocapNavigation(p, np.random.default_rng(0), colony_spheres(sim))
    occ = MarkerOcclusion(p, colony_spheres(sim))
    for k in range(300):  # 3 s, rolling over at 1 rad/s while moving along x
        t = k / p["rate_hz"]
        nav.sample(t, np.array([0.1 * t, 0.0, 0.5]), _roll(1.0 * t))
    lost = np.array([not s[3] for s in nav.samples])
    expected = np.array([not occ.tracked(s[1], s[2]) for s in nav.samples])
    assert lost.any() and not lost[:100].any()  # level at first, lost once rolled over
    assert (lost == expected).all() and nav.hidden == lost.sum()
    est = nav.estimate(3.0, np.zeros(3))
    last = max(i for i in range(len(lost)) if not lost[i])
    np.testing.assert_allclose(est.pos, nav.samples[last][1])


def test_gauss_markov_current_is_seeded_bounded_and_horizontal():
    p = {"mean_mps": [0.01, 0.0, 0.0], "mu_per_s": 0.05, "noise_amp_mps": 0.002, "limit_mps": 0.03}
    a = GaussMarkovCurrent(p, np.random.default_rng(5))
    b = GaussMarkovCurrent(p, np.random.default_rng(5))
    va = np.array([a.step(0.02) for _ in range(5000)])
    vb = np.array([b.step(0.02) for _ in range(5000)])
    assert (va == vb).all()
    assert (np.abs(va[:, :2] - p["mean_mps"][:2]) <= p["limit_mps"] + 1e-12).all()
    assert (va[:, 2] == 0).all() and va[:, :2].std() > 0


TETHER = {"enabled": True, "anchor_m": [0.0, 0.0, 2.0], "pull_n": 1.0, "diameter_m": 0.0076,
          "drag_coefficient": 2.0, "length_m": 5.0, "attachment_m": [0.0, 0.0, 0.0],
          "stop_stiffness_n_per_m": 2000.0}  # fmt: skip
LEVEL = np.eye(3).tolist()


def test_tether_pull_and_cross_flow_drag():
    teth = Tether(TETHER)
    f = teth.force(np.array([3.0, 0.0, 2.0]), np.zeros(3))
    np.testing.assert_allclose(f, [-1.0, 0.0, 0.0])  # the tender's pull, along the line
    # Moving along the line: no cross-flow drag; across it: a quarter of the paid-out
    # length's drag (velocity rising linearly from the anchor, moment balance).
    assert np.allclose(teth.force(np.array([3.0, 0, 2]), np.array([0.2, 0, 0])), [-1, 0, 0])
    f = teth.force(np.array([3.0, 0, 2]), np.array([0, 0.2, 0]))
    expected = 0.25 * (0.5 * 1000 * 2.0 * 0.0076 * 5.0) * 0.2**2
    assert f[1] == pytest.approx(-expected)


def test_tether_drag_grows_with_the_paid_out_length():
    drags = []
    for length in (2.0, 4.0, 8.0):
        teth = Tether({**TETHER, "length_m": length, "pull_n": 0.0})
        drags.append(-teth.force(np.array([1.5, 0, 2]), np.array([0, 0.3, 0]))[1])
    assert drags[0] > 0 and drags[0] < drags[1] < drags[2]
    assert drags[2] == pytest.approx(4 * drags[0])


def test_slack_tether_without_pull_exerts_nothing_and_a_taut_one_pulls_back():
    teth = Tether({**TETHER, "pull_n": 0.0, "length_m": 3.0})
    for x in (1.0, 2.9, 3.0):  # slack, nearly taut, at the stop: zero slack, zero pull
        np.testing.assert_allclose(teth.force(np.array([x, 0, 2]), np.zeros(3)), 0.0)
    pulls = [-teth.force(np.array([x, 0, 2]), np.zeros(3))[0] for x in (3.01, 3.02)]
    assert pulls == pytest.approx([20.0, 40.0])  # the stop's stiffness, towards the anchor
    assert teth.last["tension_n"] == pytest.approx(40.0)


def test_tether_attachment_off_the_centre_of_mass_gives_a_moment():
    # Attached 0.2 m aft; the anchor 3 m to port (+y) of a vehicle heading +x.
    teth = Tether({**TETHER, "attachment_m": [-0.2, 0.0, 0.0], "anchor_m": [-0.2, 3.0, 0.0]})
    force, torque = teth.wrench([0.0, 0.0, 0.0], LEVEL, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    np.testing.assert_allclose(force, [0.0, 1.0, 0.0], atol=1e-12)
    # A pull to port at the stern turns the bow to starboard: negative yaw moment.
    np.testing.assert_allclose(torque, [0.0, 0.0, -0.2], atol=1e-12)


def test_tether_over_a_colony_rests_on_it_and_pulls_towards_the_contact():
    colony = (np.array([1.5, 0.0, 1.9]), 0.3)  # its bounding sphere straddles the line
    free = Tether(TETHER)
    snagged = Tether(TETHER, [colony])
    pos = np.array([3.0, 0.0, 2.0])
    f_free, f_snag = free.force(pos, np.zeros(3)), snagged.force(pos, np.zeros(3))
    np.testing.assert_allclose(f_free, [-1.0, 0.0, 0.0])
    # The contact is on top of the sphere (the line passes above its centre): the
    # pull at the vehicle points to it, up and towards the anchor.
    contact = np.array([1.5, 0.0, 2.2])
    expected = (contact - pos) / np.linalg.norm(contact - pos)
    np.testing.assert_allclose(f_snag, expected, atol=1e-12)
    assert snagged.last["snag"] == 1.0
    assert snagged.last["path_m"] == pytest.approx(2 * np.linalg.norm(contact - pos))
    # A colony off the line changes nothing.
    clear = Tether(TETHER, [(np.array([1.5, 1.0, 1.9]), 0.3)])
    np.testing.assert_allclose(clear.force(pos, np.zeros(3)), f_free)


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
