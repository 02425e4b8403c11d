#!/usr/bin/env python3
"""Speed of the Python front (validation/python.md): fluxmap from Python against magpylib
from Python, same interpreter, same points, same run.

Run from the repository root in an environment with the package and magpylib installed
(`pip install ./python magpylib==6.3.0`):

    python validation/python_bench.py [--points N]

1. FCC-hh coils (`fields/fcc-hh.toml`): fluxmap `field_and_jacobian` (B and the full
   Jacobian, 12 numbers per point, all cores) against magpylib `getB` (B only) at 10⁶ random
   cavern points, with magpylib at equal accuracy: each coil as Gauss–Legendre current
   sheets (uniformly magnetised cylinders, as validation/bench_vs_magpylib.py builds them
   from validation/magpylib_compare.py), with the fewest sheets per coil whose largest
   relative error against fluxmap on a 20 000-point subset is at most 1e-10. Best of 2.
   The Rust tool `bench_points` (if built: `cargo build --release --example bench_points`)
   times the same evaluation on the same points, for the binding's share.
2. Call overhead: one call with one point, `field` and `field_and_jacobian`, mean over 10⁵
   calls (the FCC-hh model, so the time includes three solenoid evaluations).
3. 1 000 cuboid magnets (random sides 1–5 cm, polarizations, orientations, centres in a 2 m
   box) at 10⁵ random points of a 3 m box: fluxmap `field_and_jacobian` (the model built by
   `from_magpylib`) against magpylib `getB` of the same collection (B only), both over the
   same chunks of 10⁴ points (magpylib's vectorised evaluation holds sources × points rows).
   Best of 1; the largest relative difference of B is reported.

Writes validation/results/python_bench.json and prints it.
"""
import argparse
import json
import os
import subprocess
import tempfile
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import magpylib_compare as mc  # noqa: E402

import fluxmap  # noqa: E402


def best_of(n, f):
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best


def cuboid_bench(magpylib, n_magnets, n_points, chunk=10_000):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(11)
    rots = Rotation.random(n_magnets, random_state=12)
    mags = [
        magpylib.magnet.Cuboid(
            polarization=rng.uniform(-1.2, 1.2, 3),
            dimension=rng.uniform(0.01, 0.05, 3),
            position=rng.uniform(-1.0, 1.0, 3),
            orientation=rots[i],
        )
        for i in range(n_magnets)
    ]
    coll = magpylib.Collection(*mags)
    model = fluxmap.from_magpylib(coll)
    pts = np.ascontiguousarray(rng.uniform(-1.5, 1.5, size=(n_points, 3)))
    chunks = [pts[i : i + chunk] for i in range(0, n_points, chunk)]
    t = time.perf_counter()
    b_flux = np.concatenate([model.field_and_jacobian(c)[0] for c in chunks])
    t_flux = time.perf_counter() - t
    t = time.perf_counter()
    b_mp = np.concatenate([coll.getB(c) for c in chunks])
    t_mp = time.perf_counter() - t
    rel = np.linalg.norm(b_flux - b_mp, axis=1) / np.linalg.norm(b_mp, axis=1)
    return {
        "magnets": n_magnets,
        "points": n_points,
        "fluxmap_B_and_J_seconds": t_flux,
        "magpylib_B_only_seconds": t_mp,
        "ratio_magpylib_over_fluxmap_time": t_mp / t_flux,
        "fluxmap_ns_per_magnet_point": t_flux / (n_magnets * n_points) * 1e9,
        "max_rel_difference_B": float(np.max(rel)),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--accuracy", type=float, default=1e-10)
    ap.add_argument("--calls", type=int, default=100_000)
    ap.add_argument("--cuboids", type=int, default=1000)
    ap.add_argument("--cuboid-points", type=int, default=100_000)
    args = ap.parse_args()
    import magpylib
    import tomllib

    toml_path = mc.ROOT / "fields" / "fcc-hh.toml"
    model = fluxmap.load_sources(toml_path)
    spec = tomllib.loads(toml_path.read_text())
    coils = [(s["center"][2], s["inner_radius"], s["outer_radius"], s["length"], s["current_density"]) for s in spec["solenoid"]]
    pts = mc.cavern_points(np.random.default_rng(7), args.points, coils)
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    result = {"points": len(pts), "cpus": os.cpu_count(), "magpylib_version": magpylib.__version__}

    model.field_and_jacobian(pts[:1000])  # warm the thread pool
    t_flux = best_of(2, lambda: model.field_and_jacobian(pts))
    result["fluxmap_B_and_J"] = {"seconds": t_flux, "points_per_second": len(pts) / t_flux}
    # The same evaluation from Rust (validation/tools/bench_points.rs), same points: what the
    # binding adds at 10⁶ points (conversion of the arrays in and out).
    bench = mc.ROOT / "target" / "release" / "examples" / "bench_points"
    if bench.exists():
        with tempfile.TemporaryDirectory() as d:
            raw = pathlib.Path(d) / "points.bin"
            pts.astype("<f8").tofile(raw)
            rust = json.loads(subprocess.check_output([str(bench), str(toml_path), str(raw), "2"], text=True))
        result["rust_bench_points_B_and_J"] = {"seconds": rust["seconds"], "points_per_second": rust["points_per_second"]}
        result["python_over_rust_time"] = t_flux / rust["seconds"]

    sub = pts[:20000]
    b_ref = model.field(sub)
    col, chosen, table = mc.equal_accuracy_solenoids(coils, sub, b_ref, args.accuracy)
    result["magpylib_accuracy_scan"] = table
    t_mp = best_of(2, lambda: col.getB(pts))
    result["magpylib_B_only"] = {"sheets_per_coil": chosen, "seconds": t_mp, "points_per_second": len(pts) / t_mp}
    result["ratio_points_per_second"] = t_mp / t_flux

    one = np.array([0.5, 1.0, 1.5])
    for name in ("field", "field_and_jacobian"):
        f = getattr(model, name)
        f(one)
        n = args.calls
        t = time.perf_counter()
        for _ in range(n):
            f(one)
        result[f"one_point_{name}_us"] = (time.perf_counter() - t) / n * 1e6

    result["cuboids"] = cuboid_bench(magpylib, args.cuboids, args.cuboid_points)

    out = HERE / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "python_bench.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
