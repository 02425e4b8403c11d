#!/usr/bin/env python3
"""Side-by-side speed of fluxmap and magpylib on the FCC-hh solenoids, same machine, same run.

Run from the repository root:  python3 validation/bench_vs_magpylib.py [--points N]

fluxmap computes B and the full Jacobian (12 numbers per point, both cores via rayon);
magpylib computes B alone (3 numbers per point) for the same coils, each modelled as
Gauss–Legendre current sheets = uniformly magnetised cylinders (see magpylib_compare.py),
with the number of sheets chosen as the smallest that reaches the stated accuracy against
fluxmap on a 20 000-point subset ("equal accuracy"). It also times a 200×200×300 cavern
map with gradients through the CLI and records the child's peak RSS.

Writes validation/results/bench.json and prints a summary.
"""
import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import magpylib_compare as mc  # noqa: E402

ROOT = mc.ROOT


def main():
    mc.ensure_venv()
    import numpy as np
    import tomllib

    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--accuracy", type=float, default=1e-10, help="max relative |ΔB|/|B| magpylib must reach")
    ap.add_argument("--skip-map", action="store_true")
    args = ap.parse_args()

    subprocess.check_call(["cargo", "build", "--release", "--quiet", "--example", "bench_points"], cwd=ROOT)
    binary = mc.fluxmap_binary()
    bench = str(ROOT / "target" / "release" / "examples" / "bench_points")
    model = tomllib.loads((ROOT / "fields" / "fcc-hh.toml").read_text())
    coils = [(s["center"][2], s["inner_radius"], s["outer_radius"], s["length"], s["current_density"]) for s in model["solenoid"]]
    rng = np.random.default_rng(7)
    pts = mc.cavern_points(rng, args.points, coils)
    result = {"points": len(pts)}
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        raw = work / "points.bin"
        pts.astype("<f8").tofile(raw)
        out = subprocess.check_output([bench, str(ROOT / "fields" / "fcc-hh.toml"), str(raw), "3"], text=True)
        fx = json.loads(out)
        result["fluxmap_B_and_G"] = fx

        # Equal accuracy: the fewest sheets per coil reaching the target on a subset.
        sub = pts[:20000]
        b_ref, _ = mc.probe(binary, ROOT / "fields" / "fcc-hh.toml", sub, work)
        col, chosen, table = mc.equal_accuracy_solenoids(coils, sub, b_ref, args.accuracy)
        result["magpylib_accuracy_scan"] = table
        best = float("inf")
        for _ in range(2):
            t = time.perf_counter()
            col.getB(pts)
            best = min(best, time.perf_counter() - t)
        result["magpylib_B_only"] = {"sheets_per_coil": chosen, "seconds": best, "points_per_second": len(pts) / best}
        result["ratio_points_per_second"] = fx["points_per_second"] / result["magpylib_B_only"]["points_per_second"]

        if not args.skip_map:
            # A fresh interpreter runs the map alone, so its RUSAGE_CHILDREN peak is the map's.
            cmd = [binary, "fieldmap", "--x", "-15:15:200", "--y", "-15:15:200", "--z", "-33:33:300", "--out", str(work / "map.h5")]
            probe_rss = (
                "import resource, subprocess, sys, time; t = time.perf_counter(); "
                "subprocess.run(sys.argv[1:], check=True, stderr=subprocess.DEVNULL); "
                "print(time.perf_counter() - t, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024)"
            )
            wall, rss_mb = map(float, subprocess.check_output([sys.executable, "-c", probe_rss] + cmd, text=True).split())
            result["cavern_map_200x200x300"] = {"seconds": wall, "peak_rss_mb": rss_mb, "file_mb": (work / "map.h5").stat().st_size / 2**20}

    import magpylib

    result["magpylib_version"] = magpylib.__version__
    mc.OUT.mkdir(parents=True, exist_ok=True)
    (mc.OUT / "bench.json").write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
