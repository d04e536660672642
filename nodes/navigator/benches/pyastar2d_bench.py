"""Times pyastar2d on the weights grid written by the `astar` criterion bench.

Usage: python pyastar2d_bench.py GRID_DIR
GRID_DIR holds weights.f32 (row-major float32, little-endian, side x side, inf = obstacle)
and query.txt ("side start_row start_col goal_row goal_col repeats").
Prints one JSON line: median and mean seconds per query, and the path length in cells.
"""

import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pyastar2d


def main() -> None:
    grid_dir = Path(sys.argv[1])
    side, sr, sc, gr, gc, repeats = (int(v) for v in (grid_dir / "query.txt").read_text().split())
    weights = np.fromfile(grid_dir / "weights.f32", dtype="<f4").reshape(side, side)
    times = []
    path = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        path = pyastar2d.astar_path(weights, (sr, sc), (gr, gc), allow_diagonal=True)
        times.append(time.perf_counter() - t0)
    print(json.dumps({
        "median_s": statistics.median(times),
        "mean_s": statistics.fmean(times),
        "repeats": repeats,
        "path_cells": None if path is None else int(len(path)),
    }))


if __name__ == "__main__":
    main()
