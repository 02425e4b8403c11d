#!/usr/bin/env python3
"""fluxmap's 2-D FEM side by side with scikit-fem: the same linear problem on the same meshes,
the same error measure, and the time each code needs to reach an equal error (issue 3).

Run from the repository root:  python3 validation/skfem_compare.py [--p1-levels N] [--p2-levels N] [--repeat N]

Problem (planar, exact solution): a round conductor of radius a = 10 mm carrying a uniform
J = 1e7 A/m² along +z, in air, inside a circle of radius R = 3a on which A = 0. In the gauge
A(R) = 0 the exact potential is μ0 J a²/2 · ln(R/r) outside the wire and
μ0 J (a² − r²)/4 + μ0 J a²/2 · ln(R/a) inside; B_θ = μ0 J r/2 inside, μ0 J a²/(2r) outside.
A is constant on every circle about the wire, so A = 0 on r = R is the exact boundary
condition: both codes get it, neither needs an open boundary (fluxmap's Kelvin exterior is
not used; it requires zero net current), and only the discretisation error is left.

Meshes: fluxmap meshes the model at refinement 2^(i/2) (`--refine F --mesh-out`, Gmsh 4.1,
uniform size a/12 / F, conductor edge included); both codes then read that same .msh
(fluxmap `--mesh`, scikit-fem through meshio), so both discretise the same polygonal geometry
with the same P1 / P2 Lagrange spaces and their solutions must agree to solver round-off
(checked at the vertices and at every sample point). The comparison then measures the
implementations' cost, not their meshers.

Error measure (the same for both, computed here from each code's point values): the
relative L2 error of B over the disk r < 2a by the midpoint rule on a fixed uniform grid of
points (spacing a/200, ≈ 5·10⁵ points): sqrt(Σ|B_h − B|² / Σ|B|²). fluxmap evaluates its
solution at the points (`--sample-line`, one line per grid row), scikit-fem at the same
points with its element basis functions. The exact B is taken with the branch of the mesh
region that holds the point (the sliver between the polygonal wire edge and the true circle
is air in both discrete problems). As a check of the sampled measure, scikit-fem's solution
is also integrated element by element (its order-6 triangle rule, same disk), and so is
fluxmap's P1 field from the element values in its HDF5 result.

Timing (fastest of --repeat runs per code and level, fewer once the runs add up to 20 s;
same machine, same invocation):
  * fluxmap: wall time of the whole `fluxmap fem2d MODEL --mesh M.msh --order p --out r.h5
    --json` process (start-up, .msh read, set-up, assembly, Cholesky, HDF5 write), and its
    own `--json` timings (compute = mesh_and_build + solve_total, i.e. .msh read and set-up,
    assembly and solve); both with the default thread pool (2 cores) and RAYON_NUM_THREADS=1.
  * scikit-fem: meshio .msh read and skfem mesh, Basis, assembly of K and f, Dirichlet DOFs,
    `condense` and `skfem.solve`, timed in this process with time.perf_counter; Python
    imports are excluded. Two linear solvers, both scipy's SuperLU (single-threaded): skfem's
    default (`spsolve`: COLAMD, partial pivoting) and SuperLU set up for a symmetric matrix
    (`symmetric_superlu`, P2 only: slower than the default on larger P1 meshes); "best" takes the faster.
Time to an equal error: log(time) interpolated linearly in log(error) between levels.

Writes validation/results/skfem.json, prints Markdown tables, and exits non-zero if the two
codes' solutions differ beyond round-off, if the sampled error is more than 5 % off the
quadrature, or if the observed orders leave P1 [0.85, 1.15] / P2 [1.75, 2.25].
"""
import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import magpylib_compare as mc  # noqa: E402

MU0 = 4e-7 * math.pi  # H/m, the defined value fluxmap uses (SPEC §1)
A_WIRE = 0.01  # conductor radius a (m)
R_OUT = 3 * A_WIRE  # Dirichlet circle (m)
J0 = 1.0e7  # current density (A/m²)
# Mesh size at refinement 1 (m): below the mesher's arc edge a·5°, so that every level is
# uniform, conductor edge included (coarser sizes leave the wire's edge at a·5°).
H0 = A_WIRE / 12
EVAL_RADIUS = 2 * A_WIRE  # error disk (m)
SAMPLE_SPACING = A_WIRE / 200  # sample grid (m)
TIME_BUDGET_S = 20.0  # repeated timing runs of one code and level stop after this much

MODEL = f"""# Round conductor in air, A = 0 on r = R (exact for this problem); written by
# validation/skfem_compare.py.
[problem]
kind = "planar"
order = 1

[[circle]]
center = [0.0, 0.0]
radius = {A_WIRE!r}

[[circle]]
center = [0.0, 0.0]
radius = {R_OUT!r}
boundary = "outer"

[[region]]
name = "conductor"
label = [0.0, 0.0]
material = "air"
mesh_size = {H0!r}
current_density = {J0!r}

[[region]]
name = "air"
label = [{(A_WIRE + R_OUT) / 2!r}, 0.0]
material = "air"
mesh_size = {H0!r}

[[boundary]]
name = "outer"
condition = "dirichlet"
value = 0.0
"""


def exact_b(x, y, in_conductor):
    """Exact (Bx, By) in T; `in_conductor` selects the branch (mesh region of the point)."""
    import numpy as np

    r2 = x * x + y * y
    f = np.where(in_conductor, MU0 * J0 / 2, MU0 * J0 * A_WIRE**2 / (2 * r2))
    return np.stack([-f * y, f * x], axis=-1)


def sample_rows():
    """The grid rows inside the error disk: (y, x_first, x_last, count) with cell-centred points
    x_j = −ρ + (j + ½)δ strictly inside r < ρ (rows with fewer than 2 points dropped)."""
    rho, d = EVAL_RADIUS, SAMPLE_SPACING
    n = round(2 * rho / d)
    rows = []
    for k in range(n):
        y = -rho + (k + 0.5) * d
        half = math.sqrt(max(rho * rho - y * y, 0.0))
        j0 = math.ceil((-half + rho) / d - 0.5)
        j1 = math.floor((half + rho) / d - 0.5)
        while j0 <= j1 and (-rho + (j0 + 0.5) * d) ** 2 + y * y >= rho * rho:
            j0 += 1
        while j1 >= j0 and (-rho + (j1 + 0.5) * d) ** 2 + y * y >= rho * rho:
            j1 -= 1
        if j1 - j0 + 1 >= 2:
            rows.append((y, -rho + (j0 + 0.5) * d, -rho + (j1 + 0.5) * d, j1 - j0 + 1))
    return rows


def sample_args(rows):
    """One `--sample-line` per grid row (fluxmap spaces its points evenly from x_first to x_last)."""
    return [f"--sample-line={x0!r},{y!r}:{x1!r},{y!r}:{n}" for (y, x0, x1, n) in rows]


def run_fluxmap(binary, model, mesh, order, out_dir, extra=(), threads=None):
    """One `fluxmap fem2d` process: (wall seconds, --json summary)."""
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    cmd = [binary, "fem2d", str(model), "--mesh", str(mesh), "--order", str(order),
           "--out", str(out_dir / "r.h5"), "--json", *extra]
    t = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        sys.exit(f"fluxmap failed ({p.returncode}): {' '.join(cmd[:8])} …\n{p.stderr}")
    return wall, json.loads(p.stdout)


def symmetric_superlu(a, b):
    """SuperLU set up for a symmetric positive definite matrix: minimum-degree ordering of
    Aᵀ + A, symmetric mode, diagonal pivots (scipy's `spsolve` default, COLAMD with partial
    pivoting, ignores the symmetry; MMD_AT_PLUS_A without symmetric mode was pathologically
    slow on these P1 matrices)."""
    import scipy.sparse.linalg as spl

    lu = spl.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return lu.solve(b)


def skfem_solve(mesh_path, order, symmetric):
    """Read the .msh, assemble and solve with scikit-fem; returns (basis, A, timings). The
    linear solver is skfem's default (scipy `spsolve`) or, with `symmetric`,
    `symmetric_superlu`."""
    import meshio
    import numpy as np
    import skfem
    from skfem.helpers import dot, grad
    from skfem.io.meshio import from_meshio

    t0 = time.perf_counter()
    # The format named: from the .msh extension alone meshio tries ANSYS first.
    mesh = from_meshio(meshio.read(mesh_path, file_format="gmsh"))
    t1 = time.perf_counter()
    elem = skfem.ElementTriP1() if order == 1 else skfem.ElementTriP2()
    basis = skfem.Basis(mesh, elem)

    @skfem.BilinearForm
    def stiffness(u, v, _):
        return dot(grad(u), grad(v)) / MU0

    @skfem.LinearForm
    def source(v, _):
        return J0 * v

    k = stiffness.assemble(basis)
    f = source.assemble(basis.with_elements(mesh.subdomains["conductor"]))
    t2 = time.perf_counter()
    kw = {"solver": symmetric_superlu} if symmetric else {}
    a = skfem.solve(*skfem.condense(k, f, D=basis.get_dofs("outer")), **kw)
    t3 = time.perf_counter()
    timings = {"read_mesh": t1 - t0, "assembly": t2 - t1, "solve": t3 - t2, "total": t3 - t0}
    if not np.all(np.isfinite(a)):
        sys.exit(f"scikit-fem returned a non-finite solution on {mesh_path}")
    return basis, a, timings


def locate(mesh, pts):
    """Index of the triangle containing each point (n, 2). scikit-fem's own
    `element_finder` tests every point against the union of all candidate elements (a dense
    points × candidates array), which does not scale to 10⁵ points; this tests each point
    against its k nearest triangle centroids only."""
    import numpy as np
    from scipy.spatial import cKDTree

    p, t = mesh.p, mesh.t
    cells = np.full(len(pts), -1)
    todo = np.arange(len(pts))
    tree = cKDTree(p[:, t].mean(axis=1).T)
    for k in (8, 32, 128):
        _, cand = tree.query(pts[todo], k=min(k, t.shape[1]))
        v0, v1, v2 = (p[:, t[i, cand]] for i in range(3))  # (2, n, k)
        e1, e2, d = v1 - v0, v2 - v0, pts[todo].T[:, :, None] - v0
        det = e1[0] * e2[1] - e1[1] * e2[0]
        l1 = (d[0] * e2[1] - d[1] * e2[0]) / det
        l2 = (e1[0] * d[1] - e1[1] * d[0]) / det
        lmin = np.minimum(np.minimum(l1, l2), 1 - l1 - l2)
        best = np.argmax(lmin, axis=1)
        found = lmin[np.arange(len(todo)), best] >= -1e-12
        cells[todo[found]] = cand[np.arange(len(todo)), best][found]
        todo = todo[~found]
        if len(todo) == 0:
            return cells
    sys.exit(f"{len(todo)} sample points are outside scikit-fem's mesh, e.g. {pts[todo[0]]}")


def skfem_b_at(basis, a, pts):
    """B = (∂A/∂y, −∂A/∂x) of the scikit-fem solution at points (n, 2), evaluated with the
    element's own basis functions (as `Basis.probes` does); also whether each point's
    element is in the conductor."""
    import numpy as np

    mesh = basis.mesh
    x = pts.T
    cells = locate(mesh, pts)
    ref = basis.mapping.invF(x[:, :, np.newaxis], tind=cells)
    g = np.zeros((2, len(cells)))
    for i in range(basis.Nbfun):
        gi = basis.elem.gbasis(basis.mapping, ref, i, tind=cells)[0].grad[:, :, 0]
        g += gi * a[basis.element_dofs[i, cells]]
    in_cond = np.isin(cells, mesh.subdomains["conductor"])
    return np.stack([g[1], -g[0]], axis=-1), in_cond


def skfem_quadrature_error(basis, a):
    """Relative L2 error of B over r < 2a by Gauss quadrature of order 6 per triangle (the
    disk's edge handled by an indicator at the quadrature points)."""
    import numpy as np
    import skfem
    from skfem.helpers import grad

    mesh = basis.mesh
    cond = np.zeros(mesh.t.shape[1], bool)
    cond[mesh.subdomains["conductor"]] = True
    num = den = 0.0
    for sel, inside in ((np.nonzero(cond)[0], True), (np.nonzero(~cond)[0], False)):
        b = skfem.Basis(mesh, basis.elem, elements=sel, intorder=6)

        @skfem.Functional
        def err2(w):
            ga = grad(w["u"])
            x, y = w.x
            be = exact_b(x, y, inside)
            keep = (x * x + y * y) < EVAL_RADIUS**2
            return keep * ((ga[1] - be[..., 0]) ** 2 + (-ga[0] - be[..., 1]) ** 2)

        @skfem.Functional
        def norm2(w):
            x, y = w.x
            be = exact_b(x, y, inside)
            keep = (x * x + y * y) < EVAL_RADIUS**2
            return keep * (be[..., 0] ** 2 + be[..., 1] ** 2)

        num += err2.assemble(b, u=b.interpolate(a))
        den += norm2.assemble(b)
    return math.sqrt(num / den)


def fluxmap_p1_h5_error(h5_path):
    """Relative L2 error of fluxmap's P1 B (element-constant, read from its HDF5 result)
    over r < 2a, with scikit-fem's order-6 triangle rule (the rule of
    `skfem_quadrature_error`)."""
    import h5py
    import numpy as np
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTri

    with h5py.File(h5_path, "r") as f:
        p = f["/mesh/nodes"][...]
        t = f["/mesh/triangles"][...].astype(np.int64)
        reg = f["/mesh/triangle_region"][...]
        b = f["/B"][...]
        names = f.attrs["region_names"]
    names = (names.decode() if isinstance(names, bytes) else str(names)).split("\n")
    in_cond = reg == names.index("conductor")
    ref, w = get_quadrature(RefTri, 6)
    v0, v1, v2 = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    jac = np.abs((v1[:, 0] - v0[:, 0]) * (v2[:, 1] - v0[:, 1]) - (v2[:, 0] - v0[:, 0]) * (v1[:, 1] - v0[:, 1]))
    num = den = 0.0
    for (l1, l2), wq in zip(ref.T, w):
        q = v0 + l1 * (v1 - v0) + l2 * (v2 - v0)
        be = exact_b(q[:, 0], q[:, 1], in_cond)
        keep = (q[:, 0] ** 2 + q[:, 1] ** 2) < EVAL_RADIUS**2
        num += np.sum(wq * jac * keep * np.sum((b - be) ** 2, axis=1))
        den += np.sum(wq * jac * keep * np.sum(be**2, axis=1))
    return math.sqrt(num / den)


def vertex_agreement(h5_path, basis, a):
    """max |A_fluxmap − A_skfem| over the mesh vertices / max |A| (vertices matched by
    their coordinates, which the .msh carries exactly)."""
    import h5py
    import numpy as np

    with h5py.File(h5_path, "r") as f:
        pf, af = f["/mesh/nodes"][...], f["/A"][...]
    ps, as_ = basis.mesh.p.T, a[: basis.mesh.p.shape[1]]
    i, j = np.lexsort((pf[:, 1], pf[:, 0])), np.lexsort((ps[:, 1], ps[:, 0]))
    if pf.shape != ps.shape or not np.array_equal(pf[i], ps[j]):
        sys.exit("fluxmap's result and scikit-fem's mesh do not have the same vertices")
    return float(np.max(np.abs(af[i] - as_[j])) / np.max(np.abs(af)))


def read_samples(csv_path):
    """Points and B from fluxmap's samples CSV (its numbers round-trip exactly)."""
    import numpy as np

    d = np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=(3, 4, 5, 6))
    return d[:, :2], d[:, 2:]


def rel_l2(b, b_exact):
    """sqrt(Σ|b − b_exact|² / Σ|b_exact|²) over the sample points (equal weights: midpoint rule)."""
    import numpy as np

    return float(np.sqrt(np.sum((b - b_exact) ** 2) / np.sum(b_exact**2)))


def time_at_error(errors, times, target):
    """log(time) interpolated linearly in log(error) between the two levels that bracket
    `target` (None outside the measured range; the ends count within 1e-9 relative, as the
    two codes' errors on one mesh differ by round-off)."""
    pairs = sorted(zip(errors, times), reverse=True)
    for (e0, t0), (e1, t1) in zip(pairs, pairs[1:]):
        if e0 * (1 + 1e-9) >= target >= e1 * (1 - 1e-9) and e0 > e1:
            s = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            s = min(max(s, 0.0), 1.0)
            return math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0)))
    return None


def best_of(run, repeat, seconds):
    """The fastest of up to `repeat` runs; runs stop once they add up to TIME_BUDGET_S (at
    least one run), the same rule for both codes."""
    runs, spent = [], 0.0
    while len(runs) < repeat and (not runs or spent < TIME_BUDGET_S):
        runs.append(run())
        spent += seconds(runs[-1])
    return min(runs, key=seconds), len(runs)


def measure_level(binary, model, mesh, order, refine, rows, repeat, work):
    """Both codes on one mesh and order: errors, agreement and best-of-`repeat` timings."""
    import numpy as np

    samples = work / "samples.csv"
    _, summary = run_fluxmap(binary, model, mesh, order, work, [*sample_args(rows), "--samples", str(samples)])
    pts, b_flux = read_samples(samples)
    h5 = work / "r.h5"
    h5_error = fluxmap_p1_h5_error(h5) if order == 1 else None

    best = {}
    for label, threads in (("fluxmap", None), ("fluxmap_1thread", 1)):
        (wall, js), n = best_of(lambda: run_fluxmap(binary, model, mesh, order, work, threads=threads), repeat, lambda r: r[0])
        ts = js["timings_s"]
        best[label] = {"wall_s": wall, "compute_s": ts["mesh_and_build"] + ts["solve_total"], "timings_s": ts, "runs": n}
    # The symmetric set-up only for P2: on these P1 matrices it was slower from 30 000 DOFs
    # up, increasingly so (2.6× at 59 000 DOFs, 7.8× at 235 000), see validation/performance.md#scikit-fem-time-to-an-equal-error.
    for label, symmetric in (("skfem", False), ("skfem_symmetric", True))[: order]:
        (basis, a, ts), n = best_of(lambda: skfem_solve(mesh, order, symmetric), repeat, lambda r: r[2]["total"])
        best[label] = {**ts, "runs": n, "solver": "symmetric" if symmetric else "default"}
    best["skfem_best"] = min((best[k] for k in ("skfem", "skfem_symmetric") if k in best), key=lambda t: t["total"])

    b_skfem, in_cond = skfem_b_at(basis, a, pts)
    b_exact = exact_b(pts[:, 0], pts[:, 1], in_cond)
    scale = float(np.max(np.linalg.norm(b_exact, axis=1)))
    row = {
        "order": order,
        "refine": refine,
        "mesh": summary["mesh"],
        "dofs_fluxmap": summary["dofs"],
        "dofs_skfem": int(basis.N),
        "free_dofs_skfem": int(basis.N - len(basis.get_dofs("outer").flatten())),
        "sample_points": int(len(pts)),
        "error_sampled_fluxmap": rel_l2(b_flux, b_exact),
        "error_sampled_skfem": rel_l2(b_skfem, b_exact),
        "error_quadrature_skfem": skfem_quadrature_error(basis, a),
        "error_quadrature_fluxmap_p1_h5": h5_error,
        "max_abs_dB_fluxmap_vs_skfem_over_max_B": float(np.max(np.linalg.norm(b_flux - b_skfem, axis=1)) / scale),
        "max_abs_dA_vertices_over_max_A": vertex_agreement(h5, basis, a),
        "energy_j_per_m_fluxmap": summary["energy_j"],
        "time": best,
    }
    return row


# Which time of each code goes into an equal-error ratio.
COMPARISONS = {
    "fluxmap_wall_vs_skfem_default": (lambda r: r["time"]["fluxmap"]["wall_s"], lambda r: r["time"]["skfem"]["total"]),
    "fluxmap_wall_vs_skfem_best": (lambda r: r["time"]["fluxmap"]["wall_s"], lambda r: r["time"]["skfem_best"]["total"]),
    "fluxmap_compute_vs_skfem_best": (lambda r: r["time"]["fluxmap"]["compute_s"], lambda r: r["time"]["skfem_best"]["total"]),
    "fluxmap_1thread_wall_vs_skfem_best": (lambda r: r["time"]["fluxmap_1thread"]["wall_s"],
                                           lambda r: r["time"]["skfem_best"]["total"]),
}


def time_to_error(rows, orders, code, seconds, target):
    """Fastest interpolated time of `code` ("fluxmap" or "skfem") to `target` over `orders`."""
    ts = []
    for o in orders:
        rs = [r for r in rows if r["order"] == o]
        t = time_at_error([r[f"error_sampled_{code}"] for r in rs], [seconds(r) for r in rs], target)
        if t is not None:
            ts.append((t, o))
    return min(ts) if ts else None


def round_targets(rows, orders):
    """Errors 1, 2, 5 × 10^k that both codes' measured ranges (with `orders`) contain."""
    lo = max(min(r[f"error_sampled_{c}"] for r in rows if r["order"] in orders) for c in ("fluxmap", "skfem"))
    hi = min(max(r[f"error_sampled_{c}"] for r in rows if r["order"] in orders) for c in ("fluxmap", "skfem"))
    out = []
    for k in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1):
        out += [m * 10.0**k for m in (5, 2, 1) if lo <= m * 10.0**k <= hi]
    return sorted(out, reverse=True)


def equal_error_table(rows, orders, key_flux, key_sk):
    """At round target errors inside both codes' ranges: each code's interpolated time to
    that error with the fastest of `orders`, and the ratio."""
    out = []
    for e in round_targets(rows, orders):
        f, s = time_to_error(rows, orders, "fluxmap", key_flux, e), time_to_error(rows, orders, "skfem", key_sk, e)
        if f is not None and s is not None:
            out.append({"error": e, "fluxmap_s": f[0], "fluxmap_order": f[1], "skfem_s": s[0], "skfem_order": s[1],
                        "skfem_over_fluxmap": s[0] / f[0]})
    return out


def refine_factor(i):
    """Refinement of level i: mesh sizes H0 / 2^(i/2), so DOFs double from level to level."""
    return 2.0 ** (i / 2)


def observed_order(rows, order):
    """Convergence order of the sampled error over the last two levels (in 1/h)."""
    rs = [r for r in rows if r["order"] == order][-2:]
    return math.log(rs[0]["error_sampled_fluxmap"] / rs[1]["error_sampled_fluxmap"]) / math.log(rs[1]["refine"] / rs[0]["refine"])


def failed_checks(result):
    """What disagrees: the two codes' solutions (same mesh, same spaces: round-off only), the
    sampled error measure against element quadrature, and the convergence orders."""
    bad = []
    for r in result["levels"]:
        tag = f"P{r['order']} refine {r['refine']:.3g}"
        if r["max_abs_dB_fluxmap_vs_skfem_over_max_B"] > 1e-9 or r["max_abs_dA_vertices_over_max_A"] > 1e-10:
            bad.append(f"{tag}: fluxmap and scikit-fem solutions differ ({r['max_abs_dB_fluxmap_vs_skfem_over_max_B']:.1e} in B, "
                       f"{r['max_abs_dA_vertices_over_max_A']:.1e} in A)")
        if r["dofs_fluxmap"] != r["dofs_skfem"]:
            bad.append(f"{tag}: {r['dofs_fluxmap']} fluxmap DOFs vs {r['dofs_skfem']} scikit-fem DOFs")
        q = r["error_quadrature_skfem"]
        if abs(r["error_sampled_skfem"] / q - 1) > 0.05:
            bad.append(f"{tag}: sampled error {r['error_sampled_skfem']:.4e} vs quadrature {q:.4e}")
        h5 = r["error_quadrature_fluxmap_p1_h5"]
        if h5 is not None and abs(h5 / q - 1) > 1e-6:
            bad.append(f"{tag}: fluxmap P1 quadrature error {h5:.6e} vs scikit-fem's {q:.6e}")
    for order, (lo, hi) in ((1, (0.85, 1.15)), (2, (1.75, 2.25))):
        o = result["observed_order"][f"P{order}"]
        if not lo <= o <= hi:
            bad.append(f"P{order}: observed order {o:.3f} outside [{lo}, {hi}]")
    return bad


def main():
    mc.ensure_venv()
    import numpy as np  # noqa: F401  (imported before any timing)
    import scipy
    import skfem
    import meshio

    ap = argparse.ArgumentParser()
    ap.add_argument("--p1-levels", type=int, default=7, help="P1 levels (refinement 2^(i/2), i = 0, 1, …)")
    ap.add_argument("--p2-levels", type=int, default=5, help="P2 levels")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per code and level (best kept)")
    args = ap.parse_args()
    if min(args.p1_levels, args.p2_levels) < 2 or args.repeat < 1:
        ap.error("need at least 2 levels of each order (for the observed orders) and --repeat ≥ 1")
    binary = mc.fluxmap_binary()
    rows_grid = sample_rows()
    result = {
        "problem": {"kind": "planar round conductor, A = 0 on r = R (exact)", "a_m": A_WIRE, "R_m": R_OUT,
                    "J_A_per_m2": J0, "mesh_size_at_refine_1_m": H0, "error_disk_radius_m": EVAL_RADIUS,
                    "sample_spacing_m": SAMPLE_SPACING, "sample_rows": len(rows_grid)},
        "command": " ".join(["python3 validation/skfem_compare.py", *sys.argv[1:]]),
        "versions": {"scikit-fem": skfem.__version__, "meshio": meshio.__version__, "scipy": scipy.__version__,
                     "numpy": np.__version__, "python": sys.version.split()[0]},
        "machine": {"cpus": os.cpu_count(), "loadavg_at_start": os.getloadavg()},
        "levels": [],
    }
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        model = work / "conductor.toml"
        model.write_text(MODEL)
        for i in range(max(args.p1_levels, args.p2_levels)):
            refine = refine_factor(i)
            mesh = work / f"mesh-{i}.msh"
            subprocess.run([binary, "fem2d", str(model), "--refine", repr(refine), "--order", "1",
                            "--mesh-out", str(mesh), "--out", str(work / "r.h5"), "--json"],
                           check=True, capture_output=True)
            for order, n in ((1, args.p1_levels), (2, args.p2_levels)):
                if i < n:
                    row = measure_level(binary, model, mesh, order, refine, rows_grid, args.repeat, work)
                    result["levels"].append(row)
                    print(f"P{order} refine {refine:.3f}: {row['dofs_fluxmap']} DOFs, error {row['error_sampled_fluxmap']:.3e}, "
                          f"fluxmap {row['time']['fluxmap']['wall_s']:.3f} s wall, scikit-fem "
                          f"{row['time']['skfem']['total']:.3f} s, best {row['time']['skfem_best']['total']:.3f} s", flush=True)
    result["machine"]["loadavg_at_end"] = os.getloadavg()
    lv = result["levels"]
    result["observed_order"] = {f"P{o}": observed_order(lv, o) for o in (1, 2)}
    result["equal_error"] = {
        label: {name: equal_error_table(lv, orders, kf, ks) for name, (kf, ks) in COMPARISONS.items()}
        for label, orders in (("P1", (1,)), ("P2", (2,)))
    }
    result["failed_checks"] = failed_checks(result)
    mc.OUT.mkdir(parents=True, exist_ok=True)
    (mc.OUT / "skfem.json").write_text(json.dumps(result, indent=2))
    print_tables(result)
    if result["failed_checks"]:
        sys.exit("skfem comparison failed:\n  " + "\n  ".join(result["failed_checks"]))


def print_tables(result):
    """Markdown tables of the levels and the equal-error ratios."""
    print(f"\nscikit-fem {result['versions']['scikit-fem']}; relative L2 error of B over r < 2a "
          f"({result['levels'][0]['sample_points']} sample points); observed orders "
          f"P1 {result['observed_order']['P1']:.3f}, P2 {result['observed_order']['P2']:.3f}\n")
    print("| order | refine | DOFs | error (fluxmap = scikit-fem) | quadrature | max ΔB fluxmap−skfem | "
          "fluxmap wall | fluxmap compute | fluxmap 1 thread | scikit-fem default | scikit-fem symmetric SuperLU |")
    print("| --- " * 11 + "|")
    for r in result["levels"]:
        t = r["time"]
        sk = lambda k: f"{t[k]['total']:.3f} s ({t[k]['read_mesh']:.2f} + {t[k]['assembly']:.2f} + {t[k]['solve']:.2f})" if k in t else "—"  # noqa: E731
        print(f"| P{r['order']} | {r['refine']:.3f} | {r['dofs_fluxmap']} | {r['error_sampled_fluxmap']:.3e} = {r['error_sampled_skfem']:.3e} | "
              f"{r['error_quadrature_skfem']:.3e} | {r['max_abs_dB_fluxmap_vs_skfem_over_max_B']:.1e} | "
              f"{t['fluxmap']['wall_s']:.3f} s | {t['fluxmap']['compute_s']:.3f} s | {t['fluxmap_1thread']['wall_s']:.3f} s | "
              f"{sk('skfem')} | {sk('skfem_symmetric')} |")
    print("\nTime to an equal error (interpolated) and scikit-fem time / fluxmap time:\n")
    print("| order | error | fluxmap wall | fluxmap compute | fluxmap 1 thread | scikit-fem default | scikit-fem best | "
          "best / wall | default / wall | best / compute | best / 1 thread |")
    print("| --- " * 11 + "|")
    for label, t in result["equal_error"].items():
        for i, x in enumerate(t["fluxmap_wall_vs_skfem_best"]):
            row = {k: t[k][i] for k in COMPARISONS}
            print(f"| {label} | {x['error']:.0e} | {x['fluxmap_s']:.3f} s | {row['fluxmap_compute_vs_skfem_best']['fluxmap_s']:.3f} s | "
                  f"{row['fluxmap_1thread_wall_vs_skfem_best']['fluxmap_s']:.3f} s | {row['fluxmap_wall_vs_skfem_default']['skfem_s']:.3f} s | "
                  f"{x['skfem_s']:.3f} s | " + " | ".join(f"{row[k]['skfem_over_fluxmap']:.2f}×" for k in (
                      "fluxmap_wall_vs_skfem_best", "fluxmap_wall_vs_skfem_default", "fluxmap_compute_vs_skfem_best",
                      "fluxmap_1thread_wall_vs_skfem_best")) + " |")


if __name__ == "__main__":
    main()
