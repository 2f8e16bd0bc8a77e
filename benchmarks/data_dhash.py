"""Benchmark: all train-test and validation-test dHash distances (prints figures).

Target: the 290,160 distances of the paper's splits in <= 50 ms on 2 cores.
Hashes are random 64-bit values: the distance computation does not depend on
the image content. Run: `.venv/bin/python benchmarks/data_dhash.py`.
"""

from __future__ import annotations

import time

import numpy as np
import pandas as pd

from coralplan.data.dhash import distance_summary, near_duplicates, pair_distances

PAIRS = (("train", "test"), ("val", "test"))


def main(repeats: int = 20) -> None:
    rng = np.random.default_rng(0)
    rows = [
        {"record_id": f"{split}-{i:05d}", "split": split, "dhash": f"{int(h):016x}"}
        for split, n in (("train", 1432), ("val", 180), ("test", 180))
        for i, h in enumerate(rng.integers(0, 2**63, size=n, dtype=np.uint64))
    ]
    hashes = pd.DataFrame(rows)
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        distances = pair_distances(hashes, PAIRS)
        summary, _ = distance_summary(distances)
        near_duplicates(hashes, PAIRS, 5)
        times.append(time.perf_counter() - start)
    n_pairs = int(summary.set_index("pairs").loc["all", "n_pairs"])
    print(f"dHash pairs: {n_pairs}")
    print(
        f"distances + summary + near-duplicates: median {1000 * np.median(times):.1f} ms, "
        f"min {1000 * min(times):.1f} ms over {repeats} runs (target <= 50 ms)"
    )


if __name__ == "__main__":
    main()
