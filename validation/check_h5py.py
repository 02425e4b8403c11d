#!/usr/bin/env python3
"""Open a fluxmap HDF5 field map with h5py and validate the SPEC §6 layout.

Usage:
    python3 -m venv validation/.venv
    validation/.venv/bin/pip install -r validation/requirements.txt
    validation/.venv/bin/python validation/check_h5py.py MAP.h5 [--tol-trace 1e-6]

Checks (exit status 1 if any fails):
  * /grid/x, /grid/y, /grid/z: 1-D float64, strictly increasing, uniform to 1e-9;
  * /B [nx,ny,nz,3], /gradB [nx,ny,nz,3,3], /Bmag [nx,ny,nz] float64;
  * optional /on_source uint8 [nx,ny,nz];
  * optional disturbance datasets /force, /torque [nx,ny,nz,3], /force_max, /torque_max;
  * root attributes frame == "FCC", units, source_toml, fluxmap_version (strings);
  * /Bmag == |B| on a sample of nodes;
  * on a sample of nodes not flagged on_source: |trace(gradB)| and the antisymmetric part
    of gradB are small relative to |gradB| (div B = 0, curl B = 0 outside sources).
"""

import argparse
import sys

import h5py
import numpy as np


def as_str(v):
    """h5py returns str for variable-length strings, bytes for fixed-length ones."""
    if isinstance(v, bytes):
        return v.decode("utf-8")
    if isinstance(v, np.ndarray) and v.shape == ():
        return as_str(v[()])
    if isinstance(v, np.bytes_):
        return bytes(v).decode("utf-8")
    return v


class Checker:
    def __init__(self):
        self.failures = []

    def check(self, ok, what):
        print(("  ok   " if ok else "  FAIL ") + what)
        if not ok:
            self.failures.append(what)
        return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("path")
    ap.add_argument("--tol-trace", type=float, default=1e-6,
                    help="max |trace(G)| / |G| (and antisymmetry) on sampled nodes")
    ap.add_argument("--samples", type=int, default=2000)
    args = ap.parse_args()
    c = Checker()

    with h5py.File(args.path, "r") as f:
        print(f"file: {args.path}  (h5py {h5py.__version__}, HDF5 {h5py.version.hdf5_version})")
        print("objects:")
        f.visititems(lambda name, obj: print(
            f"  /{name}: " + (f"dataset {obj.shape} {obj.dtype}" if isinstance(obj, h5py.Dataset)
                              else "group")))
        print("root attributes:")
        for k, v in f.attrs.items():
            s = as_str(v)
            if isinstance(s, str) and len(s) > 60:
                s = s[:57].replace("\n", "\\n") + f"... ({len(as_str(v))} chars)"
            print(f"  {k} = {s!r}")

        print("checks:")
        shape = []
        for ax in "xyz":
            name = f"grid/{ax}"
            if not c.check(name in f, f"/{name} present"):
                continue
            a = f[name][...]
            c.check(f[name].dtype == np.float64 and a.ndim == 1, f"/{name} is 1-D float64 ({a.size})")
            shape.append(a.size)
            if a.size > 1:
                d = np.diff(a)
                h = (a[-1] - a[0]) / (a.size - 1)
                c.check(bool(np.all(d > 0)), f"/{name} strictly increasing")
                dev = np.max(np.abs(a - (a[0] + h * np.arange(a.size))))
                c.check(dev <= 1e-9 * h + 8 * np.finfo(float).eps * np.max(np.abs(a)),
                        f"/{name} uniform (max deviation {dev:.3e} m, h = {h:.6g} m)")
        if len(shape) != 3:
            return finish(c)
        nx, ny, nz = shape
        expected = {
            "B": (nx, ny, nz, 3),
            "gradB": (nx, ny, nz, 3, 3),
            "Bmag": (nx, ny, nz),
        }
        optional = {
            "on_source": ((nx, ny, nz), np.uint8),
            "force": ((nx, ny, nz, 3), np.float64),
            "torque": ((nx, ny, nz, 3), np.float64),
            "force_max": ((nx, ny, nz), np.float64),
            "torque_max": ((nx, ny, nz), np.float64),
        }
        for name, shp in expected.items():
            if c.check(name in f, f"/{name} present"):
                c.check(f[name].shape == shp and f[name].dtype == np.float64,
                        f"/{name} shape {f[name].shape} == {shp}, dtype {f[name].dtype}")
        for name, (shp, dt) in optional.items():
            if name in f:
                c.check(f[name].shape == shp and f[name].dtype == dt,
                        f"/{name} shape {f[name].shape} == {shp}, dtype {f[name].dtype}")
        dist = [n for n in ("force", "torque", "force_max", "torque_max") if n in f]
        c.check(len(dist) in (0, 4), f"disturbance datasets all-or-none ({dist})")

        frame = as_str(f.attrs.get("frame"))
        c.check(frame == "FCC", f"root attribute frame == 'FCC' (got {frame!r})")
        for k in ("units", "source_toml", "fluxmap_version"):
            v = as_str(f.attrs.get(k))
            c.check(isinstance(v, str), f"root attribute {k} is a string")

        if all(n in f for n in expected):
            rng = np.random.default_rng(0)
            n = nx * ny * nz
            idx = np.unique(rng.integers(0, n, size=min(args.samples, n)))
            ii, jj, kk = np.unravel_index(idx, (nx, ny, nz))
            # h5py fancy indexing needs sorted unique indices per axis; read x-planes.
            B = np.empty((idx.size, 3))
            G = np.empty((idx.size, 3, 3))
            Bm = np.empty(idx.size)
            ons = np.zeros(idx.size, dtype=bool)
            for i in np.unique(ii):
                sel = ii == i
                B[sel] = f["B"][i][jj[sel], kk[sel]]
                G[sel] = f["gradB"][i][jj[sel], kk[sel]]
                Bm[sel] = f["Bmag"][i][jj[sel], kk[sel]]
                if "on_source" in f:
                    ons[sel] = f["on_source"][i][jj[sel], kk[sel]] != 0
            c.check(bool(np.all(np.isfinite(B)) and np.all(np.isfinite(G))),
                    f"B, gradB finite on {idx.size} sampled nodes")
            c.check(bool(np.allclose(Bm, np.linalg.norm(B, axis=1), rtol=1e-12, atol=0)),
                    "Bmag == |B| on sampled nodes")
            # Inside a thick-solenoid winding curl B = mu0 J phi_hat: check that there and
            # symmetry (curl B = 0) only outside the windings named in source_toml.
            pts = np.stack([f["grid/x"][:][ii], f["grid/y"][:][jj], f["grid/z"][:][kk]], axis=1)
            winding = np.zeros(idx.size, dtype=bool)
            face = np.zeros(idx.size, dtype=bool)
            curl_expected = np.zeros((idx.size, 3))
            try:
                import tomllib
                model = tomllib.loads(as_str(f.attrs.get("source_toml")) or "")
            except Exception:
                model = {}
            mu0 = 4e-7 * np.pi
            for sol in model.get("solenoid", []):
                a = np.asarray(sol["axis"], float)
                a /= np.linalg.norm(a)
                d = pts - np.asarray(sol["center"], float)
                zeta = d @ a
                radial = d - np.outer(zeta, a)
                rho = np.linalg.norm(radial, axis=1)
                eps = 1e-9 * sol["outer_radius"]
                closed = (rho >= sol["inner_radius"] - eps) & (rho <= sol["outer_radius"] + eps) & (np.abs(zeta) <= sol["length"] / 2 + eps)
                inside = (rho > sol["inner_radius"] + eps) & (rho < sol["outer_radius"] - eps) & (np.abs(zeta) < sol["length"] / 2 - eps)
                # On a winding face the map holds the mean of the one-sided limits: skip it.
                face |= closed & ~inside
                if "current_density" in sol:
                    phi = np.cross(a, radial / np.maximum(rho, 1e-300)[:, None])
                    curl_expected[inside] += mu0 * sol["current_density"] * phi[inside]
                winding |= inside
            W = G - np.transpose(G, (0, 2, 1))
            curl = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], axis=1)
            if winding.any() and np.abs(curl_expected[winding]).max() > 0:
                err = np.linalg.norm(curl[winding] - curl_expected[winding], axis=1).max()
                ref = np.linalg.norm(curl_expected[winding], axis=1).max()
                print(f"  info {winding.sum()} sampled nodes inside solenoid windings; max |curl B - mu0 J| / mu0|J| = {err / ref:.3e}")
                c.check(err <= args.tol_trace * ref, "curl B = mu0 J phi_hat inside the windings")
            free = ~ons & ~winding & ~face
            Gn = np.linalg.norm(G[free], axis=(1, 2))
            scale = np.maximum(Gn, np.finfo(float).tiny)
            tr = np.abs(np.trace(G[free], axis1=1, axis2=2)) / scale
            asym = np.linalg.norm(G[free] - np.transpose(G[free], (0, 2, 1)), axis=(1, 2)) / scale
            mask = Gn > 0
            if mask.any():
                print(f"  info trace(G)/|G|: max {tr[mask].max():.3e}, median {np.median(tr[mask]):.3e}; "
                      f"|G-G^T|/|G|: max {asym[mask].max():.3e}")
                c.check(tr[mask].max() <= args.tol_trace, f"|trace gradB|/|gradB| <= {args.tol_trace:g}")
                c.check(asym[mask].max() <= args.tol_trace, f"|gradB - gradB^T|/|gradB| <= {args.tol_trace:g}")
    return finish(c)


def finish(c):
    if c.failures:
        print(f"FAILED: {len(c.failures)} check(s)")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
