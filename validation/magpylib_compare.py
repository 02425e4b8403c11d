#!/usr/bin/env python3
"""Compare fluxmap against magpylib (an independent implementation) at random points.

Run from the repository root:  python3 validation/magpylib_compare.py [--points N]

It creates `validation/.venv` with the pinned packages of `validation/requirements.txt`
(first run only), builds fluxmap in release mode, and compares:

1. the FCC-hh baseline (three thick solenoids) at random cavern points. magpylib has no
   thick-solenoid source, so each coil is modelled as Gauss–Legendre current sheets over the
   winding radius, each sheet as its equivalent uniformly magnetised cylinder (surface
   current K = M, polarisation μ0·J·w_i·(r_out−r_in)/2); the table shows how magpylib's
   model converges towards fluxmap as sheets are added;
2. circular loops with random axes, polylines and point dipoles (closed forms on both sides).

Results go to validation/results/magpylib.json and are printed as a Markdown table.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = ROOT / "validation" / ".venv"
OUT = ROOT / "validation" / "results"


def ensure_venv():
    """Re-exec inside validation/.venv, creating it when missing and installing
    requirements.txt again when it changed since the last install (a copy is kept in the
    venv), so an existing venv picks up newly pinned peers."""
    py = VENV / "bin" / "python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        return
    req = ROOT / "validation" / "requirements.txt"
    stamp = VENV / "installed-requirements.txt"
    if not py.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
    if not stamp.exists() or stamp.read_text() != req.read_text():
        subprocess.check_call([str(py), "-m", "pip", "install", "-q", "-r", str(req)])
        stamp.write_text(req.read_text())
    os.execv(str(py), [str(py)] + sys.argv)


def fluxmap_binary():
    subprocess.check_call(["cargo", "build", "--release", "--quiet"], cwd=ROOT)
    return str(ROOT / "target" / "release" / "fluxmap")


def probe(binary, toml_path, points, workdir):
    import numpy as np

    pts = workdir / "points.csv"
    np.savetxt(pts, points, delimiter=",", header="x_m,y_m,z_m", comments="", fmt="%.17g")
    out = workdir / "probe.csv"
    subprocess.check_call([binary, "probe", str(toml_path), "--points", str(pts), "--out", str(out)])
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    return data[:, 3:6], data[:, 6:15].reshape(-1, 3, 3)


def rel_errors(b_ref, b_test):
    import numpy as np

    return np.linalg.norm(b_test - b_ref, axis=1) / np.linalg.norm(b_ref, axis=1)


def stats(err):
    import numpy as np

    return {"max": float(np.max(err)), "p99": float(np.quantile(err, 0.99)), "median": float(np.median(err))}


def cavern_points(rng, n, coils):
    """Random points in the cavern box |x|,|y| <= 15 m, |z| <= 33 m, at least 5 cm from
    every winding cross-section (the field is smooth there for both codes)."""
    import numpy as np

    pts = []
    while len(pts) < n:
        p = rng.uniform([-15, -15, -33], [15, 15, 33], size=(4 * n, 3))
        rho = np.hypot(p[:, 0], p[:, 1])
        ok = np.ones(len(p), bool)
        for (zc, r_in, r_out, length, _j) in coils:
            inside = (rho > r_in - 0.05) & (rho < r_out + 0.05) & (np.abs(p[:, 2] - zc) < length / 2 + 0.05)
            ok &= ~inside
        pts.extend(p[ok][: n - len(pts)])
    return np.array(pts)


def magpylib_solenoids(coils, n_sheets):
    import magpylib as magpy
    import numpy as np

    mu0 = 4e-7 * np.pi
    x, w = np.polynomial.legendre.leggauss(n_sheets)
    sources = []
    for (zc, r_in, r_out, length, j) in coils:
        half = (r_out - r_in) / 2
        for xi, wi in zip(x, w):
            r = r_in + half * (xi + 1)
            k = j * wi * half  # sheet surface current (A/m)
            sources.append(magpy.magnet.Cylinder(polarization=(0, 0, mu0 * k), dimension=(2 * r, length), position=(0, 0, zc)))
    return magpy.Collection(*sources)


def equal_accuracy_solenoids(coils, sub, b_ref, accuracy):
    """The magpylib model of `coils` with the fewest sheets per coil whose largest relative
    error against `b_ref` at the points `sub` is at most `accuracy` (the largest tried if
    none is): (collection, sheets per coil, the scan as a list of dicts)."""
    import numpy as np

    chosen, table = None, []
    for n in (8, 16, 24, 32, 48, 64, 96):
        err = float(np.max(rel_errors(b_ref, magpylib_solenoids(coils, n).getB(sub))))
        table.append({"sheets_per_coil": n, "max_rel_error": err})
        if err <= accuracy:
            chosen = n
            break
    if chosen is None:
        chosen = table[-1]["sheets_per_coil"]
    return magpylib_solenoids(coils, chosen), chosen, table


def compare_fcc_hh(binary, rng, n, workdir):
    import tomllib

    model = tomllib.loads((ROOT / "fields" / "fcc-hh.toml").read_text())
    coils = [(s["center"][2], s["inner_radius"], s["outer_radius"], s["length"], s["current_density"]) for s in model["solenoid"]]
    pts = cavern_points(rng, n, coils)
    b_flux, _ = probe(binary, ROOT / "fields" / "fcc-hh.toml", pts, workdir)
    rows = []
    for n_sheets in (4, 8, 16, 32, 64):
        b_mp = magpylib_solenoids(coils, n_sheets).getB(pts)
        rows.append({"sheets_per_coil": n_sheets, **stats(rel_errors(b_flux, b_mp))})
    return {"points": len(pts), "rows": rows}


def random_unit(rng):
    import numpy as np

    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def compare_filaments(binary, rng, n, workdir):
    import magpylib as magpy
    import numpy as np
    from scipy.spatial.transform import Rotation

    loops, polys, dips, mp = [], [], [], []
    for i in range(4):
        c, a = rng.uniform(-2, 2, 3), random_unit(rng)
        r, cur = rng.uniform(0.2, 1.5), rng.uniform(-1e4, 1e4)
        loops.append(f'[[loop]]\ncenter = {c.tolist()}\naxis = {a.tolist()}\nradius = {float(r)}\ncurrent = {float(cur)}\n')
        rot = Rotation.align_vectors([a], [[0, 0, 1]])[0]
        mp.append(magpy.current.Circle(current=cur, diameter=2 * r, position=c, orientation=rot))
    for i in range(3):
        verts = rng.uniform(-2, 2, (5, 3))
        cur = rng.uniform(-1e4, 1e4)
        polys.append(f'[[polyline]]\npoints = {verts.tolist()}\ncurrent = {float(cur)}\nclosed = false\n')
        mp.append(magpy.current.Polyline(current=cur, vertices=verts))
    for i in range(3):
        p, m = rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
        dips.append(f'[[dipole]]\nposition = {p.tolist()}\nmoment = {m.tolist()}\n')
        mp.append(magpy.misc.Dipole(moment=m, position=p))
    toml_path = workdir / "filaments.toml"
    toml_path.write_text("\n".join(loops + polys + dips))
    pts = rng.uniform(-4, 4, (n, 3))
    b_flux, _ = probe(binary, toml_path, pts, workdir)
    b_mp = magpy.Collection(*mp).getB(pts)
    # magpylib uses the measured CODATA 2022 μ0 for current and dipole sources, fluxmap the
    # defined 4π·1e-7 H/m (SPEC §1): report both the raw and the μ0-rescaled agreement.
    mu0_ratio = 4e-7 * np.pi / magpy.mu_0
    return {
        "points": n,
        "magpylib_mu0": magpy.mu_0,
        "raw": stats(rel_errors(b_flux, b_mp)),
        "mu0_rescaled": stats(rel_errors(b_flux, b_mp * mu0_ratio)),
    }


def main():
    ensure_venv()
    import magpylib
    import numpy as np

    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=20000)
    args = ap.parse_args()
    binary = fluxmap_binary()
    rng = np.random.default_rng(20261212)
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        result = {
            "magpylib_version": magpylib.__version__,
            "fcc_hh_solenoids": compare_fcc_hh(binary, rng, args.points, work),
            "loops_polylines_dipoles": compare_filaments(binary, rng, args.points, work),
        }
    (OUT / "magpylib.json").write_text(json.dumps(result, indent=2))
    print(f"magpylib {result['magpylib_version']}; relative |ΔB|/|B|, fluxmap vs magpylib\n")
    print("| FCC-hh, magpylib sheets per coil | max | p99 | median |\n| --- | --- | --- | --- |")
    for r in result["fcc_hh_solenoids"]["rows"]:
        print(f"| {r['sheets_per_coil']} | {r['max']:.2e} | {r['p99']:.2e} | {r['median']:.2e} |")
    f = result["loops_polylines_dipoles"]
    print(f"\nloops + polylines + dipoles at {f['points']} points (magpylib μ0 = {f['magpylib_mu0']}):")
    for k in ("raw", "mu0_rescaled"):
        print(f"  {k}: max {f[k]['max']:.2e}, p99 {f[k]['p99']:.2e}, median {f[k]['median']:.2e}")


if __name__ == "__main__":
    main()
