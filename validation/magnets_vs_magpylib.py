#!/usr/bin/env python3
"""Permanent magnets (cuboid, cylinder: axial, diametral, tilted; sphere) against magpylib.

Run from the repository root:  python3 validation/magnets_vs_magpylib.py [--points N]

Creates/uses validation/.venv with the pinned packages of validation/requirements.txt (the
same setup as magpylib_compare.py), builds fluxmap, writes one source TOML per case, probes
fluxmap at random points (`fluxmap probe`) and compares B with magpylib's getB for the same
magnet (same position, orientation as a rotation matrix, polarization J in T, metres).
Points are drawn in a box of 3x the magnet size around it and kept only farther than 1 % of
the smallest magnet size from every surface ("near" set; "near_10pct" is its subset farther
than 10 %), plus a "far" set at 5 to 1000 sizes (where magpylib's closed forms cancel; see
validation/sources.md). Reported: max and median of |ΔB|/|B| per case and set.

Where the two differ by more than 1e-12 near a magnet (magpylib's diametral cylinder), an
independent quadrature of the surface charge at the worst points decides; the script exits
non-zero if fluxmap is not within 1e-12 of it. Writes
validation/results/magnets_vs_magpylib.json and prints a summary.
"""
import argparse
import json
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import magpylib_compare as mc  # noqa: E402

ROOT = mc.ROOT


def toml_text(kind, geom, pol, pos, rot):
    rows = ", ".join("[" + ", ".join(f"{x:.17g}" for x in r) + "]" for r in rot)
    v = lambda a: "[" + ", ".join(f"{x:.17g}" for x in a) + "]"  # noqa: E731
    if kind == "cuboid":
        g = f"dimensions = {v(geom)}"
    elif kind == "cylinder":
        g = f"diameter = {geom[0]:.17g}\nheight = {geom[1]:.17g}"
    else:
        g = f"diameter = {geom[0]:.17g}"
    return f"[[{kind}]]\nposition = {v(pos)}\n{g}\npolarization = {v(pol)}\nrotation = [{rows}]\n"


def surface_distance(kind, geom, local):
    import numpy as np

    if kind == "cuboid":
        h = np.asarray(geom) / 2
        q = np.abs(local) - h
        outside = np.linalg.norm(np.maximum(q, 0), axis=1)
        inside = np.minimum(np.max(q, axis=1), 0)
        return np.abs(outside + inside)
    if kind == "cylinder":
        a, c = geom[0] / 2, geom[1] / 2
        d = np.stack([np.hypot(local[:, 0], local[:, 1]) - a, np.abs(local[:, 2]) - c], axis=1)
        outside = np.linalg.norm(np.maximum(d, 0), axis=1)
        inside = np.minimum(np.max(d, axis=1), 0)
        return np.abs(outside + inside)
    return np.abs(np.linalg.norm(local, axis=1) - geom[0] / 2)


def gauss_composite(lo, hi, panels, n=16):
    import numpy as np

    x, w = np.polynomial.legendre.leggauss(n)
    edges = np.linspace(lo, hi, panels + 1)
    mid, half = (edges[1:] + edges[:-1]) / 2, (edges[1:] - edges[:-1]) / 2
    return (mid[:, None] + half[:, None] * x).ravel(), (half[:, None] * w).ravel()


def cylinder_charge_reference(geom, pol, local):
    """B (T) of a cylinder in its local frame from a composite Gauss-Legendre quadrature of
    its surface charge (mantle J_t·n, caps ±J_z), independent of both codes."""
    import numpy as np

    a, c = geom[0] / 2, geom[1] / 2
    phi, wphi = gauss_composite(0.0, 2 * np.pi, 256)
    z, wz = gauss_composite(-c, c, 64)
    r, wr = gauss_composite(0.0, a, 64)
    P, Z = np.meshgrid(phi, z, indexing="ij")
    W = np.outer(wphi, wz) * a * (pol[0] * np.cos(P) + pol[1] * np.sin(P))
    nodes = [np.stack([a * np.cos(P), a * np.sin(P), Z], -1).reshape(-1, 3)]
    weights = [W.ravel()]
    P, R = np.meshgrid(phi, r, indexing="ij")
    for sgn in (1.0, -1.0):
        nodes.append(np.stack([R * np.cos(P), R * np.sin(P), np.full_like(P, sgn * c)], -1).reshape(-1, 3))
        weights.append((np.outer(wphi, wr * r) * sgn * pol[2]).ravel())
    nodes, weights = np.concatenate(nodes), np.concatenate(weights)
    out = []
    for p in local:
        d = p - nodes
        r3 = np.linalg.norm(d, axis=1) ** 3
        h = (d * (weights / r3)[:, None]).sum(0) / (4 * np.pi)
        inside = np.hypot(p[0], p[1]) < a and abs(p[2]) < c
        out.append(h + (np.asarray(pol) if inside else 0.0))
    return np.array(out)


def diametral_adaptive_reference(geom, pol, local):
    """B (T) of a diametrally polarized cylinder (J_z = 0) in its local frame: the mantle
    charge J_t·n with the z' integral of each mantle line in closed form and the φ'
    integral by adaptive quadrature (scipy quad, split at the point's azimuth), accurate
    close to the mantle too; independent of both codes."""
    import numpy as np
    from scipy.integrate import quad

    a, c = geom[0] / 2, geom[1] / 2
    out = []
    for p in local:
        def field(phi, comp):
            co, si = np.cos(phi), np.sin(phi)
            px, py = p[0] - a * co, p[1] - a * si
            s2 = px * px + py * py
            z1, z2 = p[2] + c, p[2] - c
            d1, d2 = np.sqrt(s2 + z1 * z1), np.sqrt(s2 + z2 * z2)
            df = (z1 / d1 - z2 / d2) / s2
            e = (px * df, py * df, 1 / d2 - 1 / d1)[comp]
            return (pol[0] * co + pol[1] * si) * e

        phi0 = np.arctan2(p[1], p[0])
        h = [
            quad(field, phi0 - np.pi, phi0 + np.pi, args=(k,), points=[phi0], limit=2000,
                 epsabs=1e-18, epsrel=2e-14)[0]
            for k in range(3)
        ]
        h = np.array(h) * a / (4 * np.pi)
        inside = np.hypot(p[0], p[1]) < a and abs(p[2]) < c
        out.append(h + (np.asarray(pol) if inside else 0.0))
    return np.array(out)


def magpy_object(kind, geom, pol, pos, rot):
    import magpylib as magpy
    from scipy.spatial.transform import Rotation

    o = Rotation.from_matrix(rot)
    if kind == "cuboid":
        return magpy.magnet.Cuboid(polarization=pol, dimension=geom, position=pos, orientation=o)
    if kind == "cylinder":
        return magpy.magnet.Cylinder(polarization=pol, dimension=geom, position=pos, orientation=o)
    return magpy.magnet.Sphere(polarization=pol, diameter=geom[0], position=pos, orientation=o)


def main():
    mc.ensure_venv()
    import numpy as np
    from scipy.spatial.transform import Rotation

    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=20000)
    args = ap.parse_args()
    binary = mc.fluxmap_binary()
    rng = np.random.default_rng(14)
    tilt = Rotation.from_rotvec([0.3, -0.7, 0.5]).as_matrix()
    eye = np.eye(3)
    cases = {
        "cuboid": ("cuboid", [0.02, 0.03, 0.015], [0.4, -0.7, 1.2], [0.01, -0.02, 0.03], tilt),
        "cuboid_axis_aligned": ("cuboid", [0.01, 0.01, 0.04], [0.0, 0.0, 1.3], [0.0, 0.0, 0.0], eye),
        "cylinder_axial": ("cylinder", [0.02, 0.01], [0.0, 0.0, 1.2], [0.0, 0.0, 0.0], eye),
        "cylinder_diametral": ("cylinder", [0.02, 0.03], [1.1, -0.4, 0.0], [0.0, 0.0, 0.0], eye),
        "cylinder_tilted": ("cylinder", [0.01, 0.004], [0.6, 0.3, -0.9], [0.02, 0.01, -0.01], tilt),
        "sphere": ("sphere", [0.02], [0.5, -0.3, 1.0], [0.0, 0.01, 0.0], tilt),
    }
    result = {"points_per_set": args.points, "cases": {}}
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        for name, (kind, geom, pol, pos, rot) in cases.items():
            size = max(geom) if kind != "sphere" else geom[0]
            smallest = min(geom)
            (work / "m.toml").write_text(toml_text(kind, geom, pol, pos, rot))
            local = rng.uniform(-1.5 * size, 1.5 * size, size=(4 * args.points, 3))
            local = local[surface_distance(kind, geom, local) > 0.01 * smallest][: args.points]
            dirs = rng.normal(size=(args.points, 3))
            dirs /= np.linalg.norm(dirs, axis=1)[:, None]
            far_local = dirs * (size * 10 ** rng.uniform(np.log10(5), 3, size=(args.points, 1)))
            obj = magpy_object(kind, geom, pol, pos, rot)
            out = {}
            for set_name, loc in (("near", local), ("far", far_local)):
                pts = loc @ np.asarray(rot).T + np.asarray(pos)
                b_fx, _ = mc.probe(binary, work / "m.toml", pts, work)
                b_mp = obj.getB(pts)
                err = mc.rel_errors(b_mp, b_fx)
                out[set_name] = {"points": len(pts), **mc.stats(err)}
                if set_name == "near":
                    clear = surface_distance(kind, geom, loc) > 0.1 * smallest
                    out["near_10pct"] = {"points": int(clear.sum()), **mc.stats(err[clear])}
                    if kind == "cylinder":
                        # who is right where they differ most: an independent quadrature at
                        # the 5 worst points farther than 10 % from the surfaces
                        idx = np.argsort(np.where(clear, err, 0))[-5:]
                        ref = cylinder_charge_reference(geom, pol, loc[idx]) @ np.asarray(rot).T
                        out["worst5_vs_quadrature"] = {
                            "fluxmap": float(np.max(mc.rel_errors(ref, b_fx[idx]))),
                            "magpylib": float(np.max(mc.rel_errors(ref, b_mp[idx]))),
                            "local_points": loc[idx].tolist(),
                        }
                    if kind == "cylinder" and pol[2] == 0.0:
                        # the 5 worst points of the whole near set (down to 1 % from the
                        # surfaces), against an adaptive quadrature that resolves them
                        idx = np.argsort(err)[-5:]
                        ref = diametral_adaptive_reference(geom, pol, loc[idx]) @ np.asarray(rot).T
                        out["worst5_all_vs_adaptive"] = {
                            "fluxmap": float(np.max(mc.rel_errors(ref, b_fx[idx]))),
                            "magpylib": float(np.max(mc.rel_errors(ref, b_mp[idx]))),
                            "surface_distance_over_smallest": (surface_distance(kind, geom, loc[idx]) / smallest).tolist(),
                        }
            result["cases"][name] = out
            if "worst5_vs_quadrature" in out:
                w = out["worst5_vs_quadrature"]
                print(f"{'':22s} at its 5 worst points vs surface-charge quadrature: fluxmap {w['fluxmap']:.2e},"
                      f" magpylib {w['magpylib']:.2e}")
            if "worst5_all_vs_adaptive" in out:
                w = out["worst5_all_vs_adaptive"]
                print(f"{'':22s} at its 5 worst points overall vs adaptive quadrature: fluxmap {w['fluxmap']:.2e},"
                      f" magpylib {w['magpylib']:.2e}")
            print(f"{name:22s} near max {out['near']['max']:.2e} median {out['near']['median']:.1e}"
                  f" (>10% from surfaces: max {out['near_10pct']['max']:.2e})"
                  f" | far max {out['far']['max']:.2e} median {out['far']['median']:.1e}")
    result["max_near"] = max(c["near"]["max"] for c in result["cases"].values())
    result["max_far"] = max(c["far"]["max"] for c in result["cases"].values())
    mc.OUT.mkdir(parents=True, exist_ok=True)
    (mc.OUT / "magnets_vs_magpylib.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"max relative |ΔB|/|B|: near {result['max_near']:.2e}, far {result['max_far']:.2e}")
    # Pass: every case agrees to 1e-12 near the magnet, or where it does not, the independent
    # quadrature at the worst points puts fluxmap within 1e-12 (the difference is magpylib's).
    failed = []
    for name, c in result["cases"].items():
        if c["near"]["max"] <= 1e-12:
            continue
        checks = [c[k]["fluxmap"] for k in ("worst5_vs_quadrature", "worst5_all_vs_adaptive") if k in c]
        if not checks or max(checks) > 1e-12:
            failed.append(name)
    if failed:
        sys.exit(f"magnets vs magpylib: not resolved to 1e-12: {', '.join(failed)}")


if __name__ == "__main__":
    main()
