"""Selection on the suite's start frames for every adapter of a finished run, not only
the one the simulator runs (`sim.planners`).

    python benchmarks/inloop_select.py RUN_DIR [--settings full instruction_only]

For each setting and each training seed the run has an adapter of, it loads the run's base and adapter, plans every
labelled episode of `results/sim/manifest.parquet` from its start frame
(`results/sim/frames/`) and task text exactly as `sim_plans` does
(`coralplan.sim.plans.run_planner`), and prints the share whose primitive is the
reference, overall and per reference primitive. The simulated suite executes one
planner (seed 42's full adapter by default); this says how much its Select owes to
that one training seed. Prints figures; not a test. Reads the run, writes nothing.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="a finished run's folder (holding results/)")
    ap.add_argument("--settings", nargs="*", default=["full", "instruction_only"])
    args = ap.parse_args()

    from coralplan.runtime import pin_threads

    pin_threads(1)
    import pandas as pd

    from coralplan.io import read_parquet
    from coralplan.planner.api import load_planner
    from coralplan.sim import plans as plan_mod

    pin_threads(1)
    results = Path(args.run) / "results"
    manifest = read_parquet(results / "sim" / "manifest.parquet")
    manifest = manifest[manifest["labelled"]].reset_index(drop=True)
    reference = manifest["reference_primitive"].to_numpy()
    for setting in args.settings:
        found = (results / "planner" / "adapters" / setting).glob("seed*")
        for seed in sorted(int(p.name.removeprefix("seed")) for p in found):
            spec = {"name": f"{setting}-seed{seed}", "kind": "adapter", "setting": setting}
            planner = load_planner(
                {**spec, "seed": seed},
                results / "planner" / "base",
                results / "planner" / "adapters",
            )
            plans = plan_mod.run_planner(planner, manifest, results / "sim" / "frames")
            hit = plans["primitive"].to_numpy() == reference
            by = pd.Series(hit).groupby(reference).mean()
            groups = "  ".join(f"{k} {100 * v:5.1f}" for k, v in by.items())
            print(f"{spec['name']:24s} Select {100 * hit.mean():5.1f}  {groups}", flush=True)


if __name__ == "__main__":
    main()
