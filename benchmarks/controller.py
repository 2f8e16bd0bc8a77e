"""Benchmark of the waypoint controller (prints figures; not a test).

For the controller of `sim.controller` (gains by its design rule, printed with
the phase margin that rule aims at) it flies, without rendering:
- step: the reference jumps 0.30 m along the pool's x axis (unshaped) and holds
  for 15 s: overshoot, 2 cm settling time, steady error, saturation;
- approach + hold: a patch mission through `run_mission` on each target
  (shaped approach from the episode's start pose, hover at the 0.30 m
  standoff, tail): overshoot past the hover point along the approach, then over
  the scored frames (after the accepted approach + `episode.transient_s`) the
  fraction within 2 and 5 cm of the hover point (vehicle centre) and of the
  camera-to-target standoff (the patch measure), the peak error, ticks with the
  integral at its limit and thruster saturation.

Each runs on two plants: `nominal` (the controller's own model as far as the
plant allows: its rigid and added mass, the nominal drag, neutral trim,
perfect navigation; the T200 curve and the thruster lag stay) and `perturbed`
(the default plant with two standard deviations of the hardware twin's plant
errors: mass +2 %, i.e. 2.6 N heavier than trimmed, drag +30 %; and the
motion-capture navigation of the episodes); each
in still water and with the tether and a current (`--current` m/s along +x on
top of the Gauss-Markov fluctuation).

Usage: `.venv/bin/python benchmarks/controller.py [--configfile config/ci.yaml]
[--targets T1,T2,T3,T4] [--current 0.03] [--seed 7]`.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.environ.setdefault("MUJOCO_GL", "egl")
from coralplan.workflow import load_config  # noqa: E402


def plant(sim: dict, kind: str, disturbed: bool, current: float) -> dict:
    """The sim config of one plant/disturbance case (the controller keys unchanged)."""
    sim = copy.deepcopy(sim)
    if kind == "nominal":
        nom, veh = sim["controller"]["nominal"], sim["vehicle"]
        veh["mass_kg"] = nom["mass_kg"]
        veh["added_mass"] = [*nom["added_mass"], *veh["added_mass"][3:]]
        veh["damping_linear"] = [*nom["drag_linear"], *veh["damping_linear"][3:]]
        veh["damping_quadratic"] = [*nom["drag_quadratic"], *veh["damping_quadratic"][3:]]
        veh["displaced_volume_m3"] = nom["mass_kg"] / 1000.0  # neutral (fresh water)
    else:  # two s.d. of the twin's plant errors (hardware.twin mass_rel_sd, drag_rel_sd)
        twin = load_config(None)["hardware"]["twin"]
        veh = sim["vehicle"]
        veh["mass_kg"] *= 1 + 2 * twin["mass_rel_sd"]
        k = 1 + 2 * twin["drag_rel_sd"]
        veh["damping_linear"] = [k * v for v in veh["damping_linear"]]
        veh["damping_quadratic"] = [k * v for v in veh["damping_quadratic"]]
    sim["tether"]["enabled"] = disturbed
    if disturbed:
        sim["current"]["mean_mps"] = [current, 0.0, 0.0]
    else:
        sim["current"].update(mean_mps=[0.0, 0.0, 0.0], noise_amp_mps=0.0)
    sim["camera"]["rate_hz"] = sim["control_hz"]  # frames = control ticks (no rendering)
    return sim


def phase_margin(sim: dict, mass: float, damping: float, axis: int) -> tuple[float, float]:
    """(crossover rad/s, phase margin deg) of the position loop on `mass` with linear
    damping `damping` (N s/m) and the loop's modelled lags: thruster lag,
    navigation latency, the velocity filter's delay (on the D path) and half a
    control period."""
    from coralplan.sim.vehicle import design_gains

    g = design_gains(sim["controller"])
    nav = sim["navigation"]
    lat = nav["latency_s"]
    a = nav["velocity_filter"]
    vf = (1 - a) / (a * nav["rate_hz"]) + 0.5 / nav["rate_hz"]
    zoh = 0.5 / sim["control_hz"]
    w = np.logspace(-2, 2, 40000)
    s = 1j * w
    kd = g.kd[axis] - damping
    c = (g.kp[axis] + g.ki[axis] / s) * np.exp(-s * lat) + kd * s * np.exp(-s * (lat + vf))
    p = np.exp(-s * zoh) / (
        (mass * s**2 + damping * s) * (1 + sim["vehicle"]["thruster_tau_s"] * s)
    )
    loop = c * p
    i = int(np.argmin(np.abs(np.abs(loop) - 1)))
    return float(w[i]), float(180 + np.degrees(np.angle(loop[i])))


def step(sim: dict, kind: str, seed: int) -> str:
    from coralplan.sim.episode import (
        PerfectNavigation,
        PoolSim,
        control_substeps,
        disturbances,
        static_force,
    )
    from coralplan.sim.vehicle import Reference, WaypointController

    pool = PoolSim(sim)
    try:
        tid = sim["targets"][0]
        pool.reset(tid, pool.start_camera(tid, seed))
        nav_m, current, tether = disturbances(sim, seed)
        nav = PerfectNavigation(pool) if kind == "nominal" else nav_m
        pool.vehicle.tether = tether
        veh, d = pool.vehicle, pool.data
        nsub, dt_p = control_substeps(sim), sim["timestep_s"]
        dt = nsub * dt_p
        ctrl = WaypointController(sim, dt)
        ctrl.prime(static_force(pool), veh.rotation(d), veh.thrusters.curve)
        p0 = np.array(d.qpos[veh.qpos : veh.qpos + 3])
        yaw0 = float(np.arctan2(veh.rotation(d)[1, 0], veh.rotation(d)[0, 0]))
        target = p0 + np.array([0.30, 0.0, 0.0])
        ref = Reference(target, np.zeros(3), np.zeros(3), yaw0)
        nav.prime(p0, veh.rotation(d))
        xs, errs, steps = [], [], 0
        for k in range(int(15.0 / dt)):
            est = nav.estimate(k * dt, veh.body_rates(d))
            veh.thrusters.apply(d, ctrl(est, ref))
            veh.current = current.step(dt)
            for _ in range(nsub):
                if nav.due(steps * dt_p):
                    nav.sample(steps * dt_p, np.array(d.qpos[veh.qpos : veh.qpos + 3]),
                               veh.rotation(d))  # fmt: skip
                veh.apply_forces(d)
                pool.mj.mj_step(pool.model, d)
                steps += 1
            pos = np.array(d.qpos[veh.qpos : veh.qpos + 3])
            xs.append(pos[0] - p0[0])
            errs.append(np.linalg.norm(pos - target))
        xs, errs = np.array(xs), np.array(errs)
        out = np.nonzero(errs > 0.02)[0]
        settle = (out[-1] + 1) * dt if len(out) else 0.0
        sat = ctrl.saturated_ticks / len(xs)
        return (f"overshoot {100 * max(0.0, xs.max() - 0.30):5.1f} cm  settle(2 cm) "
                f"{settle:5.1f} s  error at 15 s {100 * errs[-1]:4.1f} cm  sat {sat:5.3f}")  # fmt: skip
    finally:
        pool.close()


def approach_hold(sim: dict, kind: str, target: str, seed: int) -> str:
    from coralplan.sim.episode import (
        Hooks,
        PerfectNavigation,
        PoolSim,
        disturbances,
        run_mission,
    )

    pool = PoolSim(sim)
    try:
        info = pool.targets[target]
        cam0 = pool.start_camera(target, seed)
        pool.reset(target, cam0)
        traj = pool.mapper(target).plan("patch", info.pose, cam0)
        nav_m, current, tether = disturbances(sim, seed)
        nav = PerfectNavigation(pool) if kind == "nominal" else nav_m
        pool.vehicle.tether = tether
        rows = []

        def frame(t, cmd, est, segment):  # noqa: ARG001
            pos, _, _, _ = pool.vehicle.state(pool.data)
            rows.append((t, segment, pos, np.array(pool.data.cam_xpos[pool.cam_id])))

        mission = run_mission(pool, traj, "patch", nav, current, Hooks(frame=frame))
        hover_cam = traj.cam_world[-1]
        from coralplan.sim.mapper import look_yaw, vehicle_from_camera

        cam_off = np.asarray(sim["camera"]["pos_m"])
        hover = vehicle_from_camera(hover_cam, look_yaw(hover_cam, info.pose.pos), cam_off)[0]
        start = rows[0][2]
        axis = (hover - start) / np.linalg.norm(hover - start)
        t = np.array([r[0] for r in rows])
        pos = np.stack([r[2] for r in rows])
        cam = np.stack([r[3] for r in rows])
        overshoot = max(0.0, float(((pos - hover) @ axis).max()))
        t0 = mission.t_primitive_start_s
        if t0 is None:
            return f"termination {mission.termination} before the hover"
        scored = t >= t0 + sim["episode"]["transient_s"]
        err = np.linalg.norm(pos[scored] - hover, axis=1)
        dist = np.linalg.norm(cam[scored] - info.pose.pos, axis=1)
        derr = np.abs(dist - sim["mapper"]["patch"]["standoff_m"])
        sat = mission.saturated_ticks / max(1, mission.control_ticks)
        lim = mission.integral_at_limit_ticks / max(1, mission.hold_ticks)
        return (f"{mission.termination:9s} t_prim {t0:5.1f} s  overshoot {100 * overshoot:4.1f} cm  "
                f"pos<=2/5 cm {np.mean(err <= 0.02):4.2f}/{np.mean(err <= 0.05):4.2f}  "
                f"standoff<=2/5 cm {np.mean(derr <= 0.02):4.2f}/{np.mean(derr <= 0.05):4.2f}  "
                f"max {100 * err.max():4.1f} cm  at-limit {lim:4.2f}  sat {sat:5.3f}")  # fmt: skip
    finally:
        pool.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configfile", default=None, help="override file, e.g. config/ci.yaml")
    ap.add_argument("--targets", default="T1,T2,T3,T4")
    ap.add_argument("--current", type=float, default=0.03, help="mean current (m/s, +x)")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    from coralplan.runtime import pin_threads
    from coralplan.sim.vehicle import design_gains

    pin_threads(1)
    config = load_config(args.configfile)
    sim = config["sim"]
    c = sim["controller"]
    g = design_gains(c)
    print(f"bandwidth {c['bandwidth_hz']} Hz, damping {c['damping']}: omega_n {g.omega_n:.3f} "
          f"rad/s; x, y, z: kp {np.round(g.kp, 1)} N/m, kd {np.round(g.kd, 1)} N s/m, "
          f"ki {np.round(g.ki, 2)} N/(m s); integral limit {c['integral_limit_n']} N (offset "
          f"{np.round(100 * np.asarray(c['integral_limit_n']) / g.kp, 1)} cm if wound up unopposed)")  # fmt: skip
    from coralplan.sim.vehicle import nominal_mass

    veh, dl, m_nom = sim["vehicle"], c["nominal"]["drag_linear"], nominal_mass(c["nominal"])
    added = veh["added_mass"]
    m_h = veh["mass_kg"] + 0.5 * (added[0] + added[1])
    for name, m, dmp in (("nominal surge", m_nom[0], dl[0]),
                         ("nominal sway", m_nom[1], dl[1]),
                         ("nominal heave", m_nom[2], dl[2]),
                         ("plant surge", m_h, veh["damping_linear"][0]),
                         ("plant sway", m_h, veh["damping_linear"][1]),
                         ("plant heave", veh["mass_kg"] + added[2], veh["damping_linear"][2])):  # fmt: skip
        axis = 2 if "heave" in name else 0
        wc, pm = phase_margin(sim, m, dmp, axis)
        print(f"  {name:13s} mass {m:5.1f} kg, damping {dmp:4.1f} N s/m: crossover {wc:4.2f} "
              f"rad/s, phase margin {pm:4.1f} deg")  # fmt: skip
    for kind in ("nominal", "perturbed"):
        for disturbed in (False, True):
            case = plant(sim, kind, disturbed, args.current)
            label = f"{kind:9s} {'tether+current' if disturbed else 'still water':14s}"
            print(f"{label} step     {step(case, kind, args.seed)}")
            for tid in args.targets.split(","):
                res = approach_hold(case, kind, tid, args.seed)
                print(f"{label} patch {tid}  {res}")


if __name__ == "__main__":
    main()
