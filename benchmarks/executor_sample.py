"""Per-target figures of the executor-only cohort at one water and light condition.

    python benchmarks/executor_sample.py [RESULTS] [--turbidity clear] [--lighting ambient]
                                         [--cohort reference] [--markdown]

Reads a finished run's rescored executor-only episodes
(`RESULTS/scoring/sim-<cohort>/<setting>.parquet`, one file per `scoring.settings`
entry) and prints, per target, what `docs/vehicle_model.md` quotes: the orbit
sweep (deg), the patch hold fraction under each setting's tolerance (Main, Mild,
Medium, Strict: 5 / 4 / 3 / 2 cm by default), the survey span (m) and K of each
reference primitive's episode. Nothing is simulated: the numbers are the scored
frozen logs. Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

SETTING_ORDER = ("Main", "Mild", "Medium", "Strict")


def sample(results: Path, cohort: str, turbidity: str, lighting: str) -> pd.DataFrame:
    """One row per target: sweep, hold per setting, span and K of its three episodes."""
    folder = results / "scoring" / f"sim-{cohort}"
    settings = [s for s in SETTING_ORDER if (folder / f"{s}.parquet").exists()]
    if not settings:
        raise FileNotFoundError(f"no rescored episodes under {folder}: run snakemake first")
    by_setting = {}
    for s in settings:
        frame = pd.read_parquet(folder / f"{s}.parquet")
        by_setting[s] = frame[(frame["turbidity"] == turbidity) & (frame["lighting"] == lighting)]
    main = by_setting[settings[0]].set_index(["target", "executed_primitive"])
    rows = []
    for target in sorted(main.index.get_level_values("target").unique()):
        row: dict[str, object] = {"target": target}
        for prim, column, unit in (("orbit", "sweep", "deg"), ("survey", "span", "m")):
            hit = main.loc[(target, prim)] if (target, prim) in main.index else None
            row[f"{column} ({unit})"] = (
                None if hit is None else round(float(hit["coverage_measure"]), 2)
            )
        holds = []
        for s in settings:
            frame = by_setting[s]
            hit = frame[(frame["target"] == target) & (frame["executed_primitive"] == "patch")]
            holds.append("-" if hit.empty else f"{float(hit['coverage_measure'].iloc[0]):.2f}")
        row[f"patch hold ({' / '.join(settings)})"] = " / ".join(holds)
        row["K min"] = round(float(main.loc[target]["K"].min()), 3)
        rows.append(row)
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path, nargs="?", default=Path("results"))
    ap.add_argument("--cohort", default="reference")
    ap.add_argument("--turbidity", default="clear")
    ap.add_argument("--lighting", default="ambient")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    try:
        table = sample(args.results, args.cohort, args.turbidity, args.lighting)
    except FileNotFoundError as exc:
        print(exc, file=sys.stderr)
        return 1
    if args.markdown:
        print("| " + " | ".join(table.columns) + " |")
        print("|" + "---|" * len(table.columns))
        for row in table.itertuples(index=False):
            print("| " + " | ".join("-" if v is None else str(v) for v in row) + " |")
    else:
        print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
