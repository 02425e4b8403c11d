#!/usr/bin/env python3
"""NGSolve as a peer of fluxmap's 3-D motor torque sweep (issue 4, SPEC §4.2).

Run from the repository root:
    python3 validation/ngsolve_motor.py [--fluxmap 1:3] [--study ...] [--final ...]

The same problem as `fluxmap torque-sweep meshes/motor-cst.toml` (dimensions and materials
read from that file): N42 magnet cylinder magnetized along mesh −x, coaxial nonlinear steel
cover tube with open ends, air sphere with the first-order dipole (Robin) far-field condition
`∂φ/∂n = −2φ (x·n)/|x|²` on the reduced potential φ = ψ + H_a·x, uniform applied field
B_a(θ) = B (−sin θ, 0, cos θ) in mesh axes (motor axis = mesh z); lab torque τ_z = −τ_y(mesh).

NGSolve side (netgen.occ geometry, maxh per part, curved elements for order 2): total scalar
potential ψ (H = −∇ψ) as the minimiser of the co-energy
    Π(ψ) = ∫ w′(H) dV − ∫_magnet B_r·∇ψ dV + ∮ μ0 [½κψ² + ψ(κ H_a·x + H_a·n)] dS,
whose gradient is fluxmap's residual (src/fem/three/assembly.rs), solved by NGSolve's own
`NewtonSolver` (energy line search, sparse Cholesky whose symbolic analysis is kept across
Newton steps and angles). The cover's B(H) is our curve (src/fem/bh.rs: Steffen-monotone cubic
Hermite H(B), slope μ0 past the table) sampled exactly at 64 points per table interval and
linearly interpolated in H by an order-2 `BSpline`, whose `Integrate()` is the co-energy; the
script reports the largest difference of that chord curve from the exact inverse.

Torques: weighted Maxwell stress (eggshell) with a P1 weight g = clip(1 − d/δ) of the distance d
to the body (δ = 3 mm for the magnet, which stays clear of the cover 4 mm away; δ = 5 mm for the
whole motor around its hull r ≤ r_outer, |z| ≤ L/2), integrated over air:
    τ = −∫ x × (T·∇g) dV,  T = (B⊗B − ½|B|² I)/μ0.
τ_cover = τ_total − τ_magnet (the weight g_total − g_magnet is a valid cover weight).
`∫ M × B_a dV` over the motor is reported as an independent total.

Steps: (1) self-checks (uniform field with no bodies is exact; μr = 1 bare magnet: eggshell
torque = m × B_a); (2) a refinement study of NGSolve (orders and maxh) at a subset of angles,
with the finest setting as reference; (3) full sweeps of NGSolve at the `--final` settings and
of fluxmap's CLI at the `--fluxmap` settings (ORDER:MESH_SIZE_MM, a comma list), errors of both
against the NGSolve reference at the study angles, wall times, DOFs, Newton iterations.
`uptime` is recorded with each timing (the machine is shared).

Linear cover (issue 12 item 4): `--cover-mu-r MU` replaces the B–H curve by a linear μr. The
problem is then linear, so each `--linear-settings` discretization (ORDER:MAXH_MM, coarse to
fine) solves three basis problems once (magnet alone; B_a = 1 T along mesh x and z with B_r
off; CG + BDDC) and every angle follows exactly by superposition (NgLinearMotor: the torque is
the quadratic form cᵀQc of the basis coefficients). Each setting is saved as
results/ngsolve_linear_mu<MU>_p<ORDER>_h<MAXH>.json (`--run-only` solves a subset, so settings
can run as separate processes; `--combine-only` just combines); the last setting is the
reference, its difference from the last but one the uncertainty, and fluxmap sweeps
(`--fluxmap-csv`) are compared against it: results/ngsolve_linear_reference_mu<MU>.{json,csv}.
    python3 validation/ngsolve_motor.py --cover-mu-r 1000 --linear-settings 3:2,3:1.5,4:2,3:1

Creates validation/.venv-ngsolve (from validation/requirements-ngsolve.txt) on first use.
Writes validation/results/ngsolve_motor.json and ngsolve_motor_sweep.csv.
"""
import argparse
import contextlib
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import tomllib

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = ROOT / "validation" / ".venv-ngsolve"
OUT = ROOT / "validation" / "results"
MU0 = 4e-7 * 3.141592653589793  # as src/math (exact pre-2019 value)


def ensure_venv():
    """Re-exec inside validation/.venv-ngsolve, creating it when missing and reinstalling when
    requirements-ngsolve.txt changed (a copy is kept in the venv)."""
    py = VENV / "bin" / "python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        return
    req = ROOT / "validation" / "requirements-ngsolve.txt"
    stamp = VENV / "installed-requirements.txt"
    if not py.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
        (VENV / ".gitignore").write_text("*\n")
    if not stamp.exists() or stamp.read_text() != req.read_text():
        subprocess.check_call([str(py), "-m", "pip", "install", "-q", "-r", str(req)])
        stamp.write_text(req.read_text())
    os.execv(str(py), [str(py)] + sys.argv)


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


# ---------------------------------------------------------------- B–H curve (port of src/fem/bh.rs)

class BhCurve:
    """H(B) monotone cubic Hermite with Steffen slopes, C¹ end slope 1/μ0 when monotone,
    continued with slope μ0 past the last point (the same construction as src/fem/bh.rs)."""

    def __init__(self, path):
        rows = []
        for line in pathlib.Path(path).read_text().splitlines():
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            try:
                h, b = (float(v) for v in line.split(","))
            except ValueError:
                continue  # header
            rows.append((h, b))
        if rows[0][0] > 0.0:
            rows.insert(0, (0.0, 0.0))
        self.h = [r[0] for r in rows]
        self.b = [r[1] for r in rows]
        n = len(rows)
        m = n - 1
        hb = [self.b[i + 1] - self.b[i] for i in range(m)]
        s = [(self.h[i + 1] - self.h[i]) / hb[i] for i in range(m)]
        d = [0.0] * n
        for i in range(1, m):
            p = (s[i - 1] * hb[i] + s[i] * hb[i - 1]) / (hb[i - 1] + hb[i])
            d[i] = min(p, 2.0 * s[i - 1], 2.0 * s[i])
        p0 = s[0] * (1.0 + hb[0] / (hb[0] + hb[1])) - s[1] * hb[0] / (hb[0] + hb[1])
        d[0] = min(max(p0, 0.5 * s[0]), 2.0 * s[0])
        a, c = hb[m - 1], hb[m - 2]
        pn = s[m - 1] * (1.0 + a / (a + c)) - s[m - 2] * a / (a + c)
        d[m] = min(max(pn, 0.5 * s[m - 1]), 2.0 * s[m - 1])
        alpha, beta = d[m - 1] / s[m - 1], 1.0 / (MU0 * s[m - 1])
        if m >= 2 and alpha * alpha + beta * beta <= 9.0:
            d[m] = 1.0 / MU0
        self.d = d

    def h_of_b(self, bq):
        """H (A/m) at B = bq ≥ 0 (numpy array)."""
        import numpy as np

        b, h, d = (np.asarray(v) for v in (self.b, self.h, self.d))
        bq = np.asarray(bq, dtype=float)
        i = np.clip(np.searchsorted(b, bq, side="right") - 1, 0, len(b) - 2)
        hb = b[i + 1] - b[i]
        t = (bq - b[i]) / hb
        t2, t3 = t * t, t * t * t
        val = ((2 * t3 - 3 * t2 + 1) * h[i] + (t3 - 2 * t2 + t) * hb * d[i]
               + (3 * t2 - 2 * t3) * h[i + 1] + (t3 - t2) * hb * d[i + 1])
        return np.where(bq >= b[-1], h[-1] + (bq - b[-1]) / MU0, val)

    def b_of_h(self, hq):
        """Exact inverse B(H) by bisection (numpy array, H ≥ 0)."""
        import numpy as np

        hq = np.asarray(hq, dtype=float)
        lo = np.zeros_like(hq)
        hi = np.full_like(hq, self.b[-1] + MU0 * max(float(hq.max()), 1.0))
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            below = self.h_of_b(mid) < hq
            lo = np.where(below, mid, lo)
            hi = np.where(below, hi, mid)
        return 0.5 * (lo + hi)

    def chord_table(self, per_interval=64, h_far=1e8):
        """(H, B) points exactly on the curve, `per_interval` per table interval, plus one far
        point on the μ0 line; and the largest |B_chord − B_exact| between them (T)."""
        import numpy as np

        bs = []
        for i in range(len(self.b) - 1):
            bs.extend(np.linspace(self.b[i], self.b[i + 1], per_interval, endpoint=False))
        bs.append(self.b[-1])
        bs = np.array(bs)
        hs = self.h_of_b(bs)
        hs = np.append(hs, h_far)
        bs = np.append(bs, self.b[-1] + MU0 * (h_far - self.h[-1]))
        mids = 0.5 * (hs[:-2] + hs[1:-1])
        chord = 0.5 * (bs[:-2] + bs[1:-1])
        err = float(np.max(np.abs(chord - self.b_of_h(mids))))
        return hs, bs, err


# ---------------------------------------------------------------- the motor in NGSolve

def read_motor(path):
    """Dimensions (m) and materials of a motor TOML (schema of src/io/files/motor3d_toml.rs)."""
    cfg = tomllib.loads(pathlib.Path(path).read_text())
    mm = 1e-3
    m, c = cfg["magnet"], cfg["cover"]
    if "cap_thickness_mm" in c or "bh_curve" not in c:
        sys.exit("ngsolve_motor.py models the open cover with a B-H curve only "
                 "(a linear cover: --cover-mu-r)")
    return {
        "r_m": m["radius_mm"] * mm, "l_m": m["length_mm"] * mm,
        "mu_r": m["mu_r"], "hc": m["hc_A_per_m"],
        "r_ci": c["r_inner_mm"] * mm, "r_co": c["r_outer_mm"] * mm, "l_c": c["length_mm"] * mm,
        "bh": (pathlib.Path(path).parent / c["bh_curve"]).resolve(),
        "R": cfg["mesh"]["outer_radius_mm"] * mm,
    }


def motor_mesh(mo, order, h_part, air_maxh, R, edge_maxh=None):
    """netgen.occ mesh of magnet, open cover tube and air sphere (face "outer"); maxh h_part in
    magnet and cover (`edge_maxh` along their circular edges, where the field is singular),
    curved elements of the given order."""
    import ngsolve as ng
    from netgen import occ

    mag = occ.Cylinder(occ.Pnt(0, 0, -mo["l_m"] / 2), occ.Z, r=mo["r_m"], h=mo["l_m"])
    hull = occ.Cylinder(occ.Pnt(0, 0, -mo["l_c"] / 2), occ.Z, r=mo["r_co"], h=mo["l_c"])
    hole = occ.Cylinder(occ.Pnt(0, 0, -mo["l_c"] / 2), occ.Z, r=mo["r_ci"], h=mo["l_c"])
    cov = hull - hole
    sph = occ.Sphere(occ.Pnt(0, 0, 0), R)
    sph.faces.name = "outer"
    air = sph - mag - cov
    mag.mat("magnet")
    cov.mat("cover")
    air.mat("air")
    mag.maxh = h_part
    cov.maxh = h_part
    if edge_maxh:
        for body in (mag, cov):
            for e in body.edges:
                if abs(e.start.z - e.end.z) < 1e-9:  # the circles, not the seams
                    e.maxh = edge_maxh
    geo = occ.OCCGeometry(occ.Glue([air, mag, cov]))
    mesh = ng.Mesh(geo.GenerateMesh(maxh=air_maxh))
    if order > 1:
        mesh.Curve(order)
    return mesh


class NgMotor:
    """One mesh and space of the motor; `solve(b, theta)` returns the torques."""

    def __init__(self, motor, order, h_part, air_maxh, cover="bh", mu_r_magnet=None, hc=None,
                 outer_radius=None, maxerr=1e-8):
        import ngsolve as ng

        self.ng = ng
        mo = motor
        R = outer_radius or mo["R"]
        t0 = time.perf_counter()
        self.mesh = mesh = motor_mesh(mo, order, h_part, air_maxh, R)
        self.t_mesh = time.perf_counter() - t0

        t0 = time.perf_counter()
        self.fes = fes = ng.H1(mesh, order=order)
        self.order = order
        self.psi = ng.GridFunction(fes)
        u = fes.TrialFunction()
        hvec = -ng.grad(u)
        self.ha = [ng.Parameter(0.0) for _ in range(3)]
        ha = ng.CF(tuple(self.ha))
        xv = ng.CF((ng.x, ng.y, ng.z))
        nrm = ng.specialcf.normal(3)
        kappa = 2.0 * (xv * nrm) / (xv * xv)
        mu_r = mo["mu_r"] if mu_r_magnet is None else mu_r_magnet
        br = MU0 * mu_r * (mo["hc"] if hc is None else hc)
        self.br = ng.CF((-br, 0.0, 0.0))
        self.mu_r = mu_r
        a = ng.BilinearForm(fes, symmetric=True)
        a += ng.Variation(0.5 * MU0 * hvec * hvec * ng.dx("air"))
        a += ng.Variation((0.5 * MU0 * mu_r * hvec * hvec + self.br * hvec) * ng.dx("magnet"))
        self.cover_kind = cover
        if cover == "bh":
            curve = BhCurve(mo["bh"])
            hs, bs, self.chord_err = curve.chord_table()
            self.bspline = ng.BSpline(2, [0.0] + list(hs), list(bs))
            coenergy = self.bspline.Integrate()
            a += ng.Variation(coenergy(ng.sqrt(hvec * hvec + 1e-12)) * ng.dx("cover"))
        else:  # air (self-check)
            a += ng.Variation(0.5 * MU0 * hvec * hvec * ng.dx("cover"))
        a += ng.Variation(MU0 * (0.5 * kappa * u * u + u * (kappa * (ha * xv) + ha * nrm))
                          * ng.ds("outer"))
        self.a = a
        from ngsolve.nonlinearsolvers import NewtonSolver

        self.newton = NewtonSolver(a, self.psi, inverse="sparsecholesky")
        self.maxerr = maxerr
        self._weights(mo)
        self.t_setup = time.perf_counter() - t0

    def _weights(self, mo):
        """P1 eggshell weights (nodal values of clip(1 − d/δ))."""
        import numpy as np

        ng = self.ng
        v1 = ng.H1(self.mesh, order=1)
        pts = np.array([v.point for v in self.mesh.vertices])
        if v1.ndof != len(pts):
            raise RuntimeError("P1 DOFs are not the vertices")
        rho, zz = np.hypot(pts[:, 0], pts[:, 1]), np.abs(pts[:, 2])

        def weight(r, half, delta):
            d = np.hypot(np.maximum(rho - r, 0.0), np.maximum(zz - half, 0.0))
            gf = ng.GridFunction(v1)
            gf.vec.FV().NumPy()[:] = np.clip(1.0 - d / delta, 0.0, 1.0)
            return gf

        gap = mo["r_ci"] - mo["r_m"]
        self.g_mag = weight(mo["r_m"], mo["l_m"] / 2, 0.75 * gap)
        self.g_tot = weight(mo["r_co"], mo["l_c"] / 2, 5e-3)

    def n_dofs(self):
        return self.fes.ndof

    def fields(self):
        ng = self.ng
        h = -ng.grad(self.psi)
        hm = ng.sqrt(h * h + 1e-12)
        if self.cover_kind == "bh":
            b_cover = self.bspline(hm) / hm * h
        else:
            b_cover = MU0 * h
        b = self.mesh.MaterialCF({"air": MU0 * h, "magnet": MU0 * self.mu_r * h + self.br,
                                  "cover": b_cover})
        return h, b

    def torque_z(self, gfw, b):
        """Lab τ_z = −τ_y(mesh) of the eggshell weight `gfw` (N·m)."""
        ng = self.ng
        gg = ng.grad(gfw)
        tg = (b * (b * gg) - 0.5 * (b * b) * gg) / MU0
        # τ_y(mesh) = −∫ (z T_x − x T_z);  lab τ_z = −τ_y.
        integrand = ng.z * tg[0] - ng.x * tg[2]
        return ng.Integrate(integrand, self.mesh, definedon=self.mesh.Materials("air"),
                            order=2 * self.order + 2)

    def solve(self, b_t, theta_deg):
        import math

        th = math.radians(theta_deg)
        ba = [-b_t * math.sin(th), 0.0, b_t * math.cos(th)]
        for p, v in zip(self.ha, ba):
            p.Set(v / MU0)
        status, its = self.newton.Solve(maxit=60, maxerr=self.maxerr, linesearch=True)
        if status != 0:
            raise RuntimeError(f"NGSolve Newton did not converge at θ = {theta_deg}°")
        ng = self.ng
        h, b = self.fields()
        tm = self.torque_z(self.g_mag, b)
        tt = self.torque_z(self.g_tot, b)
        mvec = b / MU0 - h
        mom = [ng.Integrate(mvec[k], self.mesh, definedon=self.mesh.Materials("magnet|cover"),
                            order=2 * self.order) for k in range(3)]
        # lab τ_z = −(m × B_a)_y = −(m_z B_ax − m_x B_az)
        mxb = -(mom[2] * ba[0] - mom[0] * ba[2])
        return {"theta_deg": theta_deg, "tau_magnet": tm, "tau_cover": tt - tm, "tau_total": tt,
                "tau_total_mxb": mxb, "newton_iterations": its, "moment": mom}


# ---------------------------------------------------------------- linear cover (issue 12 item 4)

class NgLinearMotor:
    """The motor with a linear cover μr (no B–H curve): the problem is linear in (B_r, B_a), so
    three basis potentials are solved once per discretization,
        ψ_0: magnet (B_r on) with B_a = 0,   ψ_x, ψ_z: B_a = 1 T along mesh x, z with B_r off,
    and at B_a = B(−sin θ, 0, cos θ) the potential is ψ = ψ_0 + c_x ψ_x + c_z ψ_z with
    c = (1, −B sin θ, B cos θ). The eggshell torque is a quadratic form in c: the symmetric 3×3
    matrices Q_ij = −∫ x × (T(B_i, B_j)·∇g) dV with the bilinear Maxwell stress
    T(a, b) = (a⊗b + b⊗a)/2 − ½(a·b) I (over μ0) are integrated once, τ(θ) = cᵀQc exactly.

    Discretization as NgMotor (netgen.occ, maxh per part, curved elements of the same order).
    Linear solver: CG preconditioned by NGSolve's BDDC (coarse wirebasket by sparse Cholesky),
    relative residual `tol`."""

    def __init__(self, motor, order, h_part, air_maxh, cover_mu_r, outer_radius=None,
                 tol=1e-10, log=print, edge_maxh=None):
        import ngsolve as ng
        from ngsolve.krylovspace import CGSolver

        self.ng = ng
        mo = motor
        self.order = order
        self.timings = {}
        t0 = time.perf_counter()
        self.mesh = mesh = motor_mesh(mo, order, h_part, air_maxh, outer_radius or mo["R"],
                                           edge_maxh)
        self.timings["mesh_s"] = time.perf_counter() - t0
        log(f"  mesh: {mesh.ne} tets, {self.timings['mesh_s']:.1f} s", flush=True)

        t0 = time.perf_counter()
        self.fes = fes = ng.H1(mesh, order=order)
        u, v = fes.TnT()
        xv = ng.CF((ng.x, ng.y, ng.z))
        nrm = ng.specialcf.normal(3)
        kappa = 2.0 * (xv * nrm) / (xv * xv)
        self.mu_r = mo["mu_r"]
        self.mu_c = cover_mu_r
        br = MU0 * self.mu_r * mo["hc"]
        self.br = ng.CF((-br, 0.0, 0.0))
        mur = mesh.MaterialCF({"air": 1.0, "magnet": self.mu_r, "cover": cover_mu_r})
        a = ng.BilinearForm(fes)
        a += MU0 * mur * ng.grad(u) * ng.grad(v) * ng.dx
        a += MU0 * kappa * u * v * ng.ds("outer")
        pre = ng.Preconditioner(a, "bddc")
        a.Assemble()
        self.timings["assemble_precond_s"] = time.perf_counter() - t0
        log(f"  {fes.ndof} DOFs, assembly + BDDC {self.timings['assemble_precond_s']:.1f} s",
            flush=True)
        # Right-hand sides: minus the co-energy's linear terms (see NgMotor):
        #   magnet  ∫_magnet B_r·∇v;  field e_k (B_a = 1 T, H_a = e_k/μ0)  −∮ v (κ x_k + n_k).
        rhs = []
        f = ng.LinearForm(fes)
        f += self.br * ng.grad(v) * ng.dx("magnet")
        rhs.append(f)
        for k in (0, 2):
            f = ng.LinearForm(fes)
            f += -(kappa * xv[k] + nrm[k]) * v * ng.ds("outer")
            rhs.append(f)
        t0 = time.perf_counter()
        self.psi = []
        self.cg_iterations = []
        self.residuals = []
        inv = CGSolver(a.mat, pre.mat, tol=tol, maxiter=5000)
        for f in rhs:
            f.Assemble()
            gf = ng.GridFunction(fes)
            gf.vec.data = inv * f.vec
            self.cg_iterations.append(inv.iterations)
            r = f.vec.CreateVector()
            r.data = f.vec - a.mat * gf.vec
            self.residuals.append(r.Norm() / f.vec.Norm())
            self.psi.append(gf)
        self.timings["cg_solves_s"] = time.perf_counter() - t0
        log(f"  3 CG solves {self.timings['cg_solves_s']:.1f} s, iterations "
            f"{self.cg_iterations}", flush=True)
        self.a, self.rhs = a, rhs
        NgMotor._weights(self, mo)  # the same eggshell weights

    def n_dofs(self):
        return self.fes.ndof

    def basis_b(self, i, with_br=True):
        """B of basis potential i (material-wise)."""
        ng = self.ng
        h = -ng.grad(self.psi[i])
        bm = MU0 * self.mu_r * h + (self.br if (i == 0 and with_br) else ng.CF((0, 0, 0)))
        return self.mesh.MaterialCF({"air": MU0 * h, "magnet": bm, "cover": MU0 * self.mu_c * h})

    def quadratic_forms(self):
        """Q_ij for the magnet and whole-motor weights, and the moment vectors of each basis."""
        import numpy as np

        ng = self.ng
        t0 = time.perf_counter()
        bs = [-MU0 * ng.grad(p) for p in self.psi]  # B in air
        pairs = [(i, j) for i in range(3) for j in range(i, 3)]
        comps = []
        for gfw in (self.g_mag, self.g_tot):
            gg = ng.grad(gfw)
            for i, j in pairs:
                bi, bj = bs[i], bs[j]
                tg = (0.5 * (bi * (bj * gg) + bj * (bi * gg)) - 0.5 * (bi * bj) * gg) / MU0
                comps.append(ng.z * tg[0] - ng.x * tg[2])
        vals = ng.Integrate(ng.CF(tuple(comps)), self.mesh,
                            definedon=self.mesh.Materials("air"), order=2 * self.order + 2)
        vals = np.array(vals, dtype=float).reshape(2, len(pairs))
        q = np.zeros((2, 3, 3))
        for w in range(2):
            for k, (i, j) in enumerate(pairs):
                q[w, i, j] = q[w, j, i] = vals[w, k]
        # Magnetization M = B/μ0 − H of each basis over magnet and cover.
        mcomps = []
        for i in range(3):
            m = self.basis_b(i) / MU0 + ng.grad(self.psi[i])
            mcomps += [m[0], m[1], m[2]]
        mom = np.array(ng.Integrate(ng.CF(tuple(mcomps)), self.mesh,
                                    definedon=self.mesh.Materials("magnet|cover"),
                                    order=2 * self.order), dtype=float).reshape(3, 3)
        self.timings["torque_forms_s"] = time.perf_counter() - t0
        self.q_mag, self.q_tot, self.moments = q[0], q[1], mom
        return q[0], q[1], mom

    def torques(self, b_t, theta_deg):
        import math
        import numpy as np

        th = math.radians(theta_deg)
        ba = np.array([-b_t * math.sin(th), 0.0, b_t * math.cos(th)])
        c = np.array([1.0, ba[0], ba[2]])
        tm = float(c @ self.q_mag @ c)
        tt = float(c @ self.q_tot @ c)
        m = c @ self.moments
        mxb = float(-(m[2] * ba[0] - m[0] * ba[2]))
        return {"theta_deg": theta_deg, "tau_magnet": tm, "tau_cover": tt - tm, "tau_total": tt,
                "tau_total_mxb": mxb}

    def direct_check(self, b_t, theta_deg):
        """Torques of the superposed potential evaluated directly (not by the quadratic form):
        a check of the Q-matrix algebra."""
        import math

        ng = self.ng
        th = math.radians(theta_deg)
        c = [1.0, -b_t * math.sin(th), b_t * math.cos(th)]
        psi = ng.GridFunction(self.fes)
        for ci, p in zip(c, self.psi):
            psi.vec.data += ci * p.vec
        b = -MU0 * ng.grad(psi)
        out = {}
        for name, gfw in (("tau_magnet", self.g_mag), ("tau_total", self.g_tot)):
            gg = ng.grad(gfw)
            tg = (b * (b * gg) - 0.5 * (b * b) * gg) / MU0
            out[name] = ng.Integrate(ng.z * tg[0] - ng.x * tg[2], self.mesh,
                                     definedon=self.mesh.Materials("air"),
                                     order=2 * self.order + 2)
        return out


def linear_setting(spec):
    """ORDER:MAXH_MM[:EDGE_MAXH_MM]."""
    v = spec.split(":")
    return int(v[0]), float(v[1]), (float(v[2]) if len(v) > 2 else None)


def linear_setting_path(out_dir, mu_c, order, h_mm, edge_mm=None):
    e = f"_e{edge_mm:g}" if edge_mm else ""
    return pathlib.Path(out_dir) / f"ngsolve_linear_mu{mu_c:g}_p{order}_h{h_mm:g}{e}.json"


def linear_name(r):
    e = f" edges {r['edge_maxh_mm']:g} mm" if r.get("edge_maxh_mm") else ""
    return f"P{r['order']} h={r['h_mm']:g} mm{e}"


def linear_run(motor, args, order, h_mm, edge_mm=None):
    """One discretization of the linear-cover motor: all angles by superposition."""
    import ngsolve as ng

    up0 = uptime()
    t0 = time.perf_counter()
    print(f"linear cover μr {args.cover_mu_r:g}: P{order} h={h_mm} mm edges {edge_mm} mm "
          f"({up0})", flush=True)
    s = NgLinearMotor(motor, order, h_mm * 1e-3, args.air_maxh * 1e-3, args.cover_mu_r,
                      tol=args.cg_tol, edge_maxh=edge_mm * 1e-3 if edge_mm else None)
    s.quadratic_forms()
    pts = [s.torques(args.field, th) for th in angles(args.angles)]
    wall = time.perf_counter() - t0
    chk_theta = 45.0
    direct = s.direct_check(args.field, chk_theta)
    sup = s.torques(args.field, chk_theta)
    run = {"order": order, "h_mm": h_mm, "edge_maxh_mm": edge_mm, "air_maxh_mm": args.air_maxh,
           "cover_mu_r": args.cover_mu_r, "n_dofs": s.n_dofs(), "n_tets": s.mesh.ne,
           "n_vertices": s.mesh.nv, "linear_solver": f"CG + BDDC (tol {args.cg_tol:g})",
           "cg_iterations": s.cg_iterations, "cg_rel_residuals": s.residuals, "timings_s": s.timings, "wall_s": wall,
           "threads": args.threads, "uptime_before": up0, "uptime_after": uptime(),
           "ngsolve_version": ng.__version__,
           "superposition_check": {"theta_deg": chk_theta, "direct": direct,
                                   "quadratic_form": {k: sup[k] for k in direct}},
           "Q_magnet": s.q_mag.tolist(), "Q_total": s.q_tot.tolist(),
           "moments_Am2": s.moments.tolist(), "points": pts}
    path = linear_setting_path(OUT, args.cover_mu_r, order, h_mm, edge_mm)
    path.write_text(json.dumps(run, indent=1) + "\n")
    print(f"  done: {wall:.1f} s wall, max|τ_total| "
          f"{max(abs(p['tau_total']) for p in pts):.5g} N·m -> {path.name}", flush=True)
    return run


def read_fluxmap_csv(path):
    """Points of a `fluxmap torque-sweep --csv` file (the one reader of that layout)."""
    lines = pathlib.Path(path).read_text().splitlines()
    head = lines[0].split(",")
    pts = []
    for line in lines[1:]:
        row = dict(zip(head, (float(v) for v in line.split(","))))
        pt = {"theta_deg": row["theta_deg"], "tau_magnet": row["tau_magnet_Nm"],
              "tau_cover": row["tau_cover_Nm"], "tau_total": row["tau_total_Nm"],
              "tau_total_mxb": row["tau_total_mxb_Nm"]}
        if "newton_iterations" in row:
            pt["newton_iterations"] = int(row["newton_iterations"])
        pts.append(pt)
    return {"points": pts}


def max_rel(run, ref, key, norm_key=None):
    """max over θ of |τ − τ_ref| / max|τ_ref| (norm of `norm_key`, default `key`)."""
    r = {round(p["theta_deg"], 6): p for p in ref["points"]}
    peak = max(abs(p[norm_key or key]) for p in ref["points"])
    d = []
    for p in run["points"]:
        t = round(p["theta_deg"], 6)
        if t in r:
            d.append(abs(p[key] - r[t][key]))
    if len(d) != len(r):
        sys.exit("angle sets differ")
    return max(d) / peak


def linear_combine(args, settings):
    """Reference = last setting; uncertainty = its difference from the last but one."""
    runs = []
    for o, h, e in settings:
        p = linear_setting_path(OUT, args.cover_mu_r, o, h, e)
        if p.exists():
            runs.append(json.loads(p.read_text()))
        else:
            print(f"missing {p.name}: left out", flush=True)
    if not runs:
        sys.exit("no linear runs")
    ref = runs[-1]
    keys = ("tau_total", "tau_magnet", "tau_cover")
    result = {"description": "NGSolve converged reference for the linear-cover motor sweep "
              "(issue 12 item 4); superposition of three basis solves per discretization",
              "command": "python3 validation/ngsolve_motor.py " + " ".join(sys.argv[1:]),
              "ngsolve_version": ref["ngsolve_version"], "field_T": args.field,
              "cover_mu_r": args.cover_mu_r, "angles": args.angles,
              "motor": "meshes/motor-cst.toml with the cover's bh_curve replaced by mu_r "
                       f"{args.cover_mu_r:g} (as meshes/.motor-linear.toml)",
              "reference": linear_name(ref), "note": args.linear_note,
              "uptime_at_combine": uptime(), "settings": []}
    for r in runs:
        e = {k: v for k, v in r.items() if k != "points"}
        e["diff_vs_reference"] = {k: max_rel(r, ref, k) for k in keys}
        e["diff_vs_reference_rel_max_abs_total"] = {k: max_rel(r, ref, k, "tau_total")
                                                   for k in keys}
        e["points"] = r["points"]
        result["settings"].append(e)
    if len(runs) >= 2:
        prev = runs[-2]
        peak = max(abs(p["tau_total"]) for p in ref["points"])
        result["uncertainty"] = {
            "definition": f"reference minus the last-but-one setting ({linear_name(prev)})",
            "max_rel": {k: max_rel(prev, ref, k) for k in keys},
            "max_rel_to_max_abs_total": {k: max_rel(prev, ref, k, "tau_total") for k in keys},
            "per_angle_abs_Nm": [{k: abs(a[k] - b[k]) for k in keys} | {"theta_deg": a["theta_deg"]}
                                 for a, b in zip(ref["points"], prev["points"])],
            "per_angle_rel_to_max_abs_total": [abs(a["tau_total"] - b["tau_total"]) / peak
                                               for a, b in zip(ref["points"], prev["points"])]}
    comp = []
    for spec in [s for s in args.fluxmap_csv.split(",") if s]:
        name, path = spec.split("=", 1)
        if not pathlib.Path(path).exists():
            print(f"missing fluxmap CSV {path}", flush=True)
            continue
        f = read_fluxmap_csv(path)
        row = {"fluxmap": name, "csv": path}
        row["max_rel"] = {k: max_rel(f, ref, k) for k in keys}
        row["max_rel_to_max_abs_total"] = {k: max_rel(f, ref, k, "tau_total") for k in keys}
        row["max_rel_vs_last_but_one"] = (
            {k: max_rel(f, runs[-2], k) for k in keys} if len(runs) >= 2 else None)
        comp.append(row)
    result["fluxmap_comparison"] = comp
    out = OUT / f"ngsolve_linear_reference_mu{args.cover_mu_r:g}.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    cols = ["tau_magnet", "tau_cover", "tau_total", "tau_total_mxb"]
    lines = ["theta_deg," + ",".join(f"{c}_Nm" for c in cols)
             + (",tau_total_uncertainty_Nm" if len(runs) >= 2 else "")]
    for i, p in enumerate(ref["points"]):
        v = [f"{p['theta_deg']:g}"] + [f"{p[c]:.10g}" for c in cols]
        if len(runs) >= 2:
            v.append(f"{abs(p['tau_total'] - runs[-2]['points'][i]['tau_total']):.3g}")
        lines.append(",".join(v))
    out.with_suffix(".csv").write_text("\n".join(lines) + "\n")
    print(json.dumps({"reference": result["reference"],
                      "uncertainty": {k: v for k, v in result.get("uncertainty", {}).items()
                                      if k.startswith("max")},
                      "settings": [{"s": linear_name(e), "dofs": e["n_dofs"],
                                    "wall_s": round(e["wall_s"], 1),
                                    "diff": e["diff_vs_reference"]} for e in result["settings"]],
                      "fluxmap": comp}, indent=1))


def linear_main(args, motor):
    settings = [linear_setting(s) for s in args.linear_settings.split(",") if s]
    if not args.combine_only:
        only = [linear_setting(s) for s in args.run_only.split(",") if s] or settings
        for o, h, e in only:
            linear_run(motor, args, o, h, e)
    linear_combine(args, settings)


def angles(spec):
    """START:STOP:N (STOP included) or a comma list of degrees."""
    if ":" not in spec:
        return [float(v) for v in spec.split(",")]
    start, stop, n = spec.split(":")
    n = int(n)
    return [float(start) + (float(stop) - float(start)) * k / (n - 1) for k in range(n)]


def setting(spec):
    order, h = spec.split(":")
    return int(order), float(h)


def ng_sweep(motor, order, h_mm, air_mm, b_t, angs, **kw):
    t0 = time.perf_counter()
    s = NgMotor(motor, order, h_mm * 1e-3, air_mm * 1e-3, **kw)
    pts = []
    for th in angs:
        pts.append(s.solve(b_t, th))
    wall = time.perf_counter() - t0
    return {"order": order, "h_mm": h_mm, "air_maxh_mm": air_mm, "n_dofs": s.n_dofs(),
            "n_tets": s.mesh.ne, "t_mesh_s": s.t_mesh, "t_setup_s": s.t_setup,
            "wall_s": wall, "solve_s": wall - s.t_mesh - s.t_setup, "uptime": uptime(),
            "chord_err_T": getattr(s, "chord_err", None), "points": pts}


def self_checks(motor, b_t):
    """Exact checks of the NGSolve model itself (coarse P2 mesh)."""
    import numpy as np
    import ngsolve as ng

    out = {}
    # 1. No bodies (all air): ψ = −H_a·x exactly.
    s = NgMotor(motor, 2, 3e-3, 20e-3, cover="air", mu_r_magnet=1.0, hc=0.0)
    s.solve(b_t, 30.0)
    th = np.radians(30.0)
    ha = np.array([-np.sin(th), 0.0, np.cos(th)]) * b_t / MU0
    exact = -(ha[0] * ng.x + ha[1] * ng.y + ha[2] * ng.z)
    err = ng.sqrt(ng.Integrate((s.psi - exact) ** 2, s.mesh))
    ref = ng.sqrt(ng.Integrate(exact ** 2, s.mesh))
    out["uniform_field_psi_rel_l2"] = err / ref
    # 2. μr = 1 magnet alone: torque = m × B_a exactly, m = B_r V/μ0 along −x.
    s = NgMotor(motor, 2, 2e-3, 20e-3, cover="air", mu_r_magnet=1.0)
    p = s.solve(b_t, 30.0)
    vol = ng.Integrate(1.0, s.mesh, definedon=s.mesh.Materials("magnet"))
    m_x = -MU0 * motor["hc"] * vol / MU0
    exact_tau = -(0.0 - m_x * b_t * np.cos(th))
    out["bare_magnet_mu1"] = {"tau_eggshell": p["tau_magnet"], "tau_total_eggshell": p["tau_total"],
                              "tau_exact_mxb": exact_tau,
                              "rel_err": abs(p["tau_magnet"] - exact_tau) / abs(exact_tau),
                              "rel_err_total": abs(p["tau_total"] - exact_tau) / abs(exact_tau)}
    return out


def fluxmap_sweep(order, h_mm, b_t, angle_spec, tolerance, build=True):
    if build:
        subprocess.check_call(["cargo", "build", "--release", "--quiet"], cwd=ROOT)
    binary = ROOT / "target" / "release" / "fluxmap"
    with tempfile.TemporaryDirectory() as d:
        csv = pathlib.Path(d) / "s.csv"
        cmd = [str(binary), "torque-sweep", "meshes/motor-cst.toml", "--field", str(b_t),
               "--angles", angle_spec, "--order", str(order), "--mesh-size", str(h_mm),
               "--tolerance", str(tolerance),
               "--out", str(pathlib.Path(d) / "s.h5"), "--csv", str(csv), "--json"]
        up = uptime()
        t0 = time.perf_counter()
        r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True)
        wall = time.perf_counter() - t0
        summary = json.loads(r.stdout)
        pts = read_fluxmap_csv(csv)["points"]
    g = summary["geometries"][0]
    cmd[2] = "meshes/motor-cst.toml"
    return {"order": order, "h_mm": h_mm, "n_dofs": g["n_dofs"], "n_tets": g["n_tets"],
            "wall_s": wall, "fluxmap_wall_s": g["wall_s"], "timings_s": g["timings_s"],
            "uptime_before": up, "uptime_after": uptime(),
            "command": "fluxmap " + " ".join(cmd[1:]).replace(d, "<tmp>"), "points": pts}


def error_vs(run, ref, key="tau_total"):
    """max |τ − τ_ref| / max |τ_ref| over the reference's angles."""
    r = {p["theta_deg"]: p[key] for p in ref["points"]}
    m = max(abs(v) for v in r.values())
    diffs = [abs(p[key] - r[p["theta_deg"]]) for p in run["points"] if p["theta_deg"] in r]
    if len(diffs) != len(r):
        sys.exit(f"the run's angles do not cover the reference's {sorted(r)}")
    return max(diffs) / m


def brief(run):
    its = [p["newton_iterations"] for p in run["points"]]
    return {k: v for k, v in run.items() if k != "points"} | {
        "newton_min": min(its), "newton_max": max(its), "newton_mean": sum(its) / len(its)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--field", type=float, default=0.3)
    ap.add_argument("--angles", default="0:360:73", help="full sweep START:STOP:N (degrees)")
    ap.add_argument("--study-angles", default="0,45,75",
                    help="angles of the refinement study (range or comma list)")
    ap.add_argument("--study", default="1:3,2:3,2:2",
                    help="NGSolve ORDER:MAXH_MM settings of the refinement study; the last is "
                         "the reference")
    ap.add_argument("--final", default="", help="NGSolve settings for full sweeps (default: "
                    "the cheapest study setting within 1 %% of the reference; none: no sweep)")
    ap.add_argument("--fluxmap-tolerance", type=float, default=1e-6,
                    help="fluxmap's relative Newton residual (torque-sweep --tolerance)")
    ap.add_argument("--fluxmap", default="1:3", help="fluxmap ORDER:MESH_SIZE_MM settings "
                    "(comma list) for full sweeps; empty to skip")
    ap.add_argument("--fluxmap-study-angles", default="0:90:7",
                    help="fluxmap angles (START:STOP:N) covering the study angles")
    ap.add_argument("--air-maxh", type=float, default=20.0, help="NGSolve air maxh (mm)")
    ap.add_argument("--r-check", action="store_true", help="also solve the study's last but one "
                    "setting with the outer sphere at 2R (far-field R dependence)")
    ap.add_argument("--no-self-checks", action="store_true")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--out", default=str(OUT / "ngsolve_motor.json"))
    ap.add_argument("--cover-mu-r", type=float, default=None,
                    help="linear cover of this μr instead of the B-H curve: superposition of "
                         "three basis solves per setting (issue 12 item 4); writes "
                         "results/ngsolve_linear_*.json and ngsolve_linear_reference_mu<MU>.{json,csv}")
    ap.add_argument("--linear-settings", default="3:2,4:2,3:1.5",
                    help="ORDER:MAXH_MM[:EDGE_MAXH_MM] settings of the linear mode, coarse to "
                         "fine; the last "
                         "is the reference, its difference from the last but one the uncertainty")
    ap.add_argument("--run-only", default="", help="linear mode: solve only these settings "
                    "(the others are read from their saved results/ngsolve_linear_*.json)")
    ap.add_argument("--combine-only", action="store_true",
                    help="linear mode: no solves, combine the saved settings")
    ap.add_argument("--cg-tol", type=float, default=1e-10, help="linear mode: CG tolerance")
    ap.add_argument("--linear-note", default="", help="linear mode: a note stored in the "
                    "combined reference JSON")
    ap.add_argument("--fluxmap-csv", default="",
                    help="linear mode: NAME=CSV,... fluxmap linear sweeps to compare")
    args = ap.parse_args()

    ensure_venv()
    import ngsolve as ng

    ng.SetNumThreads(args.threads)
    # NGSolve's task manager spins while it waits: on an oversubscribed machine one thread
    # without it was 7x faster per Newton step than two with it.
    tasks = ng.TaskManager() if args.threads > 1 else contextlib.nullcontext()
    motor = read_motor(ROOT / "meshes" / "motor-cst.toml")
    if args.cover_mu_r is not None:
        with tasks:
            linear_main(args, motor)
        return
    result = {"ngsolve_version": ng.__version__, "field_T": args.field, "threads": args.threads,
              "command": "python3 validation/ngsolve_motor.py " + " ".join(sys.argv[1:]),
              "motor": {k: str(v.relative_to(ROOT)) if k == "bh" else v
                        for k, v in motor.items()}}
    with tasks:
        if not args.no_self_checks:
            result["self_checks"] = self_checks(motor, args.field)
            print(json.dumps(result["self_checks"], indent=1), flush=True)

        study = []
        for spec in [s for s in args.study.split(",") if s]:
            o, h = setting(spec)
            run = ng_sweep(motor, o, h, args.air_maxh, args.field, angles(args.study_angles))
            study.append(run)
            save_partial(args.out, {"study_so_far": study})
            print(f"study P{o} h={h} mm: {run['n_dofs']} DOFs, {run['wall_s']:.1f} s "
                  f"({run['uptime']})", flush=True)
        ref = study[-1]
        for run in study:
            run["err_total_vs_ref"] = error_vs(run, ref)
            run["err_magnet_vs_ref"] = error_vs(run, ref, "tau_magnet")
            run["err_cover_vs_ref"] = error_vs(run, ref, "tau_cover")
        result["study_angles"] = args.study_angles
        result["reference"] = f"{ref['order']}:{ref['h_mm']}"
        result["study"] = study
        if args.r_check and len(study) >= 2:
            o, h = study[-2]["order"], study[-2]["h_mm"]
            far = ng_sweep(motor, o, h, args.air_maxh, args.field, angles(args.study_angles),
                           outer_radius=2 * motor["R"])
            far["diff_total_vs_R"] = error_vs(far, study[-2])
            result["r_check"] = brief(far) | {"outer_radius_m": 2 * motor["R"]}

        if args.final == "none":
            finals = []
        elif args.final:
            finals = [setting(s) for s in args.final.split(",") if s]
        else:
            ok = [r for r in study[:-1] if r["err_total_vs_ref"] <= 0.01] or [ref]
            best = min(ok, key=lambda r: r["wall_s"])
            finals = [(best["order"], best["h_mm"])]
        full = []
        for o, h in finals:
            run = ng_sweep(motor, o, h, args.air_maxh, args.field, angles(args.angles))
            run["err_total_vs_ref"] = error_vs(run, ref)
            full.append(run)
            save_partial(args.out, {"study": study, "ngsolve_full_so_far": full})
            print(f"NGSolve full sweep P{o} h={h} mm: {run['wall_s']:.1f} s", flush=True)
    result["ngsolve_full"] = full

    # fluxmap at the same settings list: over the study angles (accuracy against the NGSolve
    # reference, time per angle) and over the full sweep (curves side by side).
    flux_study, flux = [], []
    for spec in [s for s in args.fluxmap.split(",") if s]:
        o, h = setting(spec)
        run = fluxmap_sweep(o, h, args.field, args.fluxmap_study_angles, args.fluxmap_tolerance,
                           build=not args.no_build)
        run["err_total_vs_ref"] = error_vs(run, ref)
        run["err_magnet_vs_ref"] = error_vs(run, ref, "tau_magnet")
        run["err_cover_vs_ref"] = error_vs(run, ref, "tau_cover")
        flux_study.append(run)
        print(f"fluxmap study P{o} h={h} mm: {run['wall_s']:.1f} s, err vs ref "
              f"{run['err_total_vs_ref']:.4f}", flush=True)
        if args.angles != args.fluxmap_study_angles:
            run = fluxmap_sweep(o, h, args.field, args.angles, args.fluxmap_tolerance, build=False)
            flux.append(run)
            print(f"fluxmap full sweep P{o} h={h} mm: {run['wall_s']:.1f} s", flush=True)
    result["fluxmap_study"] = flux_study
    result["fluxmap_full"] = flux

    # Per-angle cost at equal accuracy (study angles, both codes against the NGSolve reference)
    # and the full curves side by side.
    comp = []
    for fs in flux_study:
        per_angle_f = fs["fluxmap_wall_s"] / len(fs["points"])
        row = {"fluxmap": f"{fs['order']}:{fs['h_mm']}", "fluxmap_err_total_vs_ref":
               fs["err_total_vs_ref"], "fluxmap_s_per_angle": per_angle_f}
        eq = [r for r in study[:-1] if r["err_total_vs_ref"] <= fs["err_total_vs_ref"]]
        if eq:
            e = min(eq, key=lambda r: r["wall_s"])
            row["ngsolve_equal_accuracy"] = f"{e['order']}:{e['h_mm']}"
            row["ngsolve_err_total_vs_ref"] = e["err_total_vs_ref"]
            row["ngsolve_s_per_angle"] = e["wall_s"] / len(e["points"])
            row["wall_ratio_fluxmap_over_ngsolve"] = per_angle_f / row["ngsolve_s_per_angle"]
        comp.append(row)
    for f in flux:
        for n in full:
            peak = max(abs(p["tau_total"]) for p in n["points"])
            nd = {p["theta_deg"]: p for p in n["points"]}
            row = {"fluxmap": f"{f['order']}:{f['h_mm']}", "ngsolve": f"{n['order']}:{n['h_mm']}",
                   "full_sweep_wall_ratio_fluxmap_over_ngsolve": f["wall_s"] / n["wall_s"]}
            for key in ("tau_total", "tau_magnet", "tau_cover"):
                row[f"max_diff_{key}_rel_max_abs_total"] = max(
                    abs(p[key] - nd[p["theta_deg"]][key]) for p in f["points"]) / peak
            comp.append(row)
    result["comparison"] = comp

    summary = dict(result)
    summary["study"] = [brief(r) | {"points": r["points"]} for r in study]
    summary["ngsolve_full"] = [brief(r) for r in full]
    summary["fluxmap_study"] = [brief(r) | {"points": r["points"]} for r in flux_study]
    summary["fluxmap_full"] = [brief(r) for r in flux]
    pathlib.Path(args.out).write_text(json.dumps(summary, indent=1) + "\n")
    write_csv(pathlib.Path(args.out).with_name(pathlib.Path(args.out).stem + "_sweep.csv"),
              full, flux)
    write_csv(pathlib.Path(args.out).with_name(pathlib.Path(args.out).stem + "_study.csv"),
              study, [])
    pathlib.Path(str(args.out) + ".partial").unlink(missing_ok=True)
    print(json.dumps(comp, indent=1))


def save_partial(out, data):
    """Keep what has been computed if a long run is stopped (`<out>.partial`)."""
    pathlib.Path(out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(str(out) + ".partial").write_text(json.dumps(data, indent=1) + "\n")


def write_csv(path, full, flux):
    cols = ["tau_magnet", "tau_cover", "tau_total", "tau_total_mxb", "newton_iterations"]
    runs = [(f"ngsolve_p{r['order']}_h{r['h_mm']}", r) for r in full] + \
           [(f"fluxmap_p{r['order']}_h{r['h_mm']}", r) for r in flux]
    if not runs:
        return
    head = ["theta_deg"] + [f"{name}_{c}{'' if c == 'newton_iterations' else '_Nm'}"
                            for name, _ in runs for c in cols]
    thetas = [p["theta_deg"] for p in runs[0][1]["points"]]
    lines = [",".join(head)]
    for i, th in enumerate(thetas):
        vals = [f"{th:g}"]
        for _, r in runs:
            p = r["points"][i]
            vals += [f"{p[c]:.10g}" for c in cols]
        lines.append(",".join(vals))
    path.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
