#!/usr/bin/env python3
"""fluxmap's multigrid-preconditioned CG beside PETSc's CG + GAMG on one linear 3-D system
(issue 12 item 5).

Run from the repository root:
    python3 validation/petsc_gamg.py --order p2 --h 0.56
    python3 validation/petsc_gamg.py --order p1 --h 0.24

One invocation, back to back on the same machine state:
 1. `cargo run --release --example system_export -- --order O --h H --out DIR` assembles the
    linear motor system (meshes/motor-cst.toml, cover μr 1000, 0.3 T along mesh x), solves it
    with fluxmap's SA-AMG + CG on the rayon pool (2 threads on this machine), reports its
    numbers and writes the full symmetric CSR matrix, b and its solution x as .npy files;
 2. the same example with RAYON_NUM_THREADS=1 (no export) for the equal-core comparison;
 3. one fresh Python process per PETSc solver (so that each peak RSS is its own): loads the
    matrix into a SeqAIJ, KSPCG with the unpreconditioned residual norm, zero initial guess,
    rtol = fluxmap's tolerance (½ the default Newton tolerance 1e-10 = 5e-11, `‖b − Ax‖₂ ≤
    rtol ‖b‖₂`, src/fem/newton.rs), atol 0, and PCGAMG with PETSc's defaults (plus the
    variants of --gamg-variants); setup = KSPSetUp (= PCSetUp), solve = KSPSolve, timed with
    perf_counter; a second KSPSolve from zero gives the solve time without first-use costs.
    hypre BoomerAMG is used when the PETSc build has it (`--download-hypre` needs a download
    outside the package registries, so the default build has not);
 4. the relative difference of each solution from fluxmap's, a side-by-side table, and
    validation/results/petsc_gamg_<order>.json.

PETSc runs sequentially (no MPI, OMP_NUM_THREADS=1). Peak RSS is VmHWM of each process;
"setup ΔRSS" is the growth of VmRSS over the preconditioner set-up, and "hierarchy" the bytes
of the coarse operators and transfers (fluxmap: Amg::bytes less the finest matrix and its
refresh map; PETSc: 12 B per stored entry + 4 B per row of every coarse operator and
interpolation, from MatGetInfo; the smoothers' work vectors are not counted on either side).

Creates validation/.venv-petsc from validation/requirements-petsc.txt on first use (PETSc is
built from source by pip: ≈ 25 min on 2 cores in all; the build log goes to
validation/.venv-petsc/petsc-build.log), installing the Debian packages liblapack-dev and
libblas-dev first when they are missing (apt-get, as root or through sudo).
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = ROOT / "validation" / ".venv-petsc"
OUT = ROOT / "validation" / "results"
DEBIAN_PACKAGES = ["liblapack-dev", "libblas-dev"]
PETSC_CONFIGURE = ("--with-mpi=0 --with-fc=0 --with-debugging=0 --with-x=0 "
                   "COPTOPTFLAGS=-O3 CXXOPTFLAGS=-O3")


def ensure_venv():
    """Re-exec inside validation/.venv-petsc, creating it when missing and reinstalling when
    requirements-petsc.txt changed (a copy is kept in the venv). The pins are installed one
    at a time in file order; petsc4py without build isolation (see the requirements file)."""
    py = VENV / "bin" / "python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        return
    req = ROOT / "validation" / "requirements-petsc.txt"
    stamp = VENV / "installed-requirements.txt"
    if not py.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
        (VENV / ".gitignore").write_text("*\n")
    if not stamp.exists() or stamp.read_text() != req.read_text():
        ensure_blas_lapack()
        env = dict(os.environ, PETSC_CONFIGURE_OPTIONS=PETSC_CONFIGURE)
        pins = [ln.split("#")[0].strip() for ln in req.read_text().splitlines()]
        with open(VENV / "petsc-build.log", "a") as log:
            for pin in filter(None, pins):
                print(f"installing {pin} (log: {log.name})", flush=True)
                extra = ["--no-build-isolation"] if pin.startswith("petsc4py") else []
                subprocess.check_call([str(py), "-m", "pip", "install", "-v", *extra, pin],
                                      stdout=log, stderr=subprocess.STDOUT, env=env)
        stamp.write_text(req.read_text())
    os.execv(str(py), [str(py)] + sys.argv)


def ensure_blas_lapack():
    """PETSc's configure needs BLAS and LAPACK: install Debian's liblapack-dev and
    libblas-dev when they are missing (as root, or through sudo)."""
    missing = [p for p in DEBIAN_PACKAGES
               if subprocess.run(["dpkg", "-s", p], capture_output=True).returncode != 0]
    if not missing:
        return
    sudo = [] if os.geteuid() == 0 else ["sudo"]
    print(f"installing {' '.join(missing)} (apt-get)", flush=True)
    subprocess.check_call(sudo + ["apt-get", "update", "-q"])
    subprocess.check_call(sudo + ["apt-get", "install", "-y", "-q", *missing],
                          env=dict(os.environ, DEBIAN_FRONTEND="noninteractive"))


def status_bytes(key):
    for line in pathlib.Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024
    return 0


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


# ---------------------------------------------------------------- PETSc worker (own process)

def petsc_worker(args):
    """Load DIR's system into PETSc, solve it with --pc and the options --petsc-options, and
    print one JSON line."""
    import numpy as np
    import petsc4py
    petsc4py.init(["petsc_gamg"] + args.petsc_options.split())
    from petsc4py import PETSc

    d = pathlib.Path(args.worker)
    n_b = np.load(d / "b.npy")
    n = n_b.size
    t = time.perf_counter()
    ip = np.load(d / "indptr.npy").astype(PETSc.IntType)
    ix = np.load(d / "indices.npy").astype(PETSc.IntType)
    a = PETSc.Mat().createAIJ(size=(n, n), csr=(ip, ix, np.load(d / "data.npy")),
                              comm=PETSc.COMM_SELF)
    del ip, ix
    a.setOption(PETSc.Mat.Option.SPD, True)
    a.assemble()
    load_s = time.perf_counter() - t
    b = a.createVecLeft()
    b.array[:] = n_b
    x = a.createVecRight()
    ksp = PETSc.KSP().create(comm=PETSc.COMM_SELF)
    ksp.setOperators(a)
    ksp.setType("cg")
    ksp.setNormType(PETSc.KSP.NormType.UNPRECONDITIONED)
    ksp.setTolerances(rtol=args.tol, atol=0.0, max_it=args.max_it)
    pc = ksp.getPC()
    pc.setType(args.pc)
    if args.pc == "hypre":
        pc.setHYPREType("boomeramg")
    ksp.setFromOptions()
    rss0 = status_bytes("VmRSS")
    t = time.perf_counter()
    ksp.setUp()
    setup_s = time.perf_counter() - t
    setup_rss = status_bytes("VmRSS") - rss0
    t = time.perf_counter()
    ksp.solve(b, x)
    solve_s = time.perf_counter() - t
    its = ksp.getIterationNumber()
    reason = ksp.getConvergedReason()
    b_norm = b.norm()
    rel = ksp.getResidualNorm() / b_norm
    r = b.duplicate()
    a.mult(x, r)
    r.aypx(-1.0, b)
    true_rel = r.norm() / b_norm
    x_arr = x.array.copy()
    x.set(0.0)
    t = time.perf_counter()
    ksp.solve(b, x)
    resolve_s = time.perf_counter() - t

    levels, hier, op_nnz = [], 0, []
    if args.pc == "gamg":
        nl = pc.getMGLevels()
        for lev in range(nl - 1, -1, -1):  # PETSc numbers the coarsest level 0
            op = pc.getMGSmoother(lev).getOperators()[0]
            m = op.getSize()[0]
            nz = int(op.getInfo()["nz_used"])
            levels.append(m)
            op_nnz.append(nz)
            if lev < nl - 1:
                hier += 12 * nz + 4 * (m + 1)
            if lev > 0:
                p = pc.getMGInterpolation(lev)
                hier += 12 * int(p.getInfo()["nz_used"]) + 4 * (p.getSize()[0] + 1)
    view = d / f"petsc_{args.pc}_view.txt"
    pc.view(PETSc.Viewer().createASCII(str(view), comm=PETSc.COMM_SELF))
    version = ".".join(map(str, PETSc.Sys.getVersion()))
    x_ref = np.load(d / "x.npy")
    diff = float(np.linalg.norm(x_arr - x_ref) / np.linalg.norm(x_ref))
    print(json.dumps({
        "solver": f"PETSc {version} CG + {args.pc.upper()}",
        "petsc_options": args.petsc_options,
        "threads": 1,
        "unknowns": n,
        "nnz_full": int(a.getInfo()["nz_used"]),
        "load_s": load_s,
        "setup_s": setup_s,
        "solve_s": solve_s,
        "resolve_s": resolve_s,
        "iterations": its,
        "converged_reason": int(reason),
        "rel_residual": rel,
        "true_rel_residual": true_rel,
        "tolerance": args.tol,
        "levels": levels,
        "operator_complexity": sum(op_nnz) / op_nnz[0] if op_nnz else None,
        "hierarchy_bytes": hier,
        "setup_rss_increase_bytes": setup_rss,
        "peak_rss_bytes": status_bytes("VmHWM"),
        "x_rel_diff_from_fluxmap": diff,
        "pc_view": view.read_text().splitlines(),
    }))


# ---------------------------------------------------------------- driver

def run_json(cmd, env=None, label="", timeout=None):
    """Run `cmd`, return its last stdout line as JSON; None when it ran out of `timeout`."""
    print(f"[{time.strftime('%H:%M:%S')}] {label}: {' '.join(cmd)}  ({uptime()})", flush=True)
    try:
        p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        print(f"{label}: no result within {timeout} s, left out", flush=True)
        return None
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise SystemExit(f"{label} failed ({p.returncode})")
    rec = json.loads(p.stdout.strip().splitlines()[-1])
    rec["uptime"] = uptime()
    return rec


def has_hypre():
    from petsc4py import PETSc
    try:
        pc = PETSc.PC().create(comm=PETSc.COMM_SELF)
        pc.setType("hypre")
        return True
    except PETSc.Error:
        return False


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--order", choices=["p1", "p2"], default="p2")
    ap.add_argument("--h", type=float, default=0.56, help="element size (mm)")
    ap.add_argument("--gamg-variants", default="",
                    help="';'-separated extra PETSc option strings, one GAMG run each "
                         "(e.g. '-pc_gamg_threshold 0.02')")
    ap.add_argument("--worker-timeout", type=float, default=900.0,
                    help="seconds allowed to each PETSc solver process (default 900)")
    ap.add_argument("--keep-export", action="store_true",
                    help="keep target/system_export/ORDER_hH (else deleted at the end)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--pc", default="gamg", help=argparse.SUPPRESS)
    ap.add_argument("--petsc-options", default="", help=argparse.SUPPRESS)
    ap.add_argument("--tol", type=float, default=5e-11, help=argparse.SUPPRESS)
    ap.add_argument("--max-it", type=int, default=2000, help=argparse.SUPPRESS)
    args = ap.parse_args()
    ensure_venv()
    if args.worker:
        return petsc_worker(args)

    subprocess.check_call(["cargo", "build", "--release", "--example", "system_export"],
                          cwd=ROOT)
    exe = str(ROOT / "target" / "release" / "examples" / "system_export")
    export = ROOT / "target" / "system_export" / f"{args.order}_h{args.h}"
    base = [exe, "--order", args.order, "--h", str(args.h)]
    rows = [run_json(base + ["--out", str(export)], label="fluxmap (rayon pool)")]
    env1 = dict(os.environ, RAYON_NUM_THREADS="1")
    rows.append(run_json(base, env=env1, label="fluxmap (1 thread)"))
    fx = rows[0]
    worker = [sys.executable, __file__, "--worker", str(export), "--tol", str(fx["tolerance"])]
    envp = dict(os.environ, OMP_NUM_THREADS="1")
    runs = [("gamg", "")] + [("gamg", v.strip()) for v in args.gamg_variants.split(";")
                             if v.strip()]
    if has_hypre():
        runs.append(("hypre", ""))
    for pc, opt in runs:
        rec = run_json(worker + ["--pc", pc, "--petsc-options", opt], env=envp,
                       label=f"PETSc {pc} {opt}".strip(), timeout=args.worker_timeout)
        if rec is not None:
            rows.append(rec)
    for r in rows[:2]:
        r["x_rel_diff_from_fluxmap"] = 0.0

    mb = 1 / 2**20
    head = ("solver", "thr", "unknowns", "setup s", "solve s", "its", "rel. res.",
            "hierarchy MB", "setup ΔRSS MB", "peak RSS MB", "‖Δx‖/‖x‖")
    lines = [head]
    for r in rows:
        name = r["solver"] + (f" {r['petsc_options']}" if r.get("petsc_options") else "")
        lines.append((name, str(r["threads"]), f"{r['unknowns']:,}".replace(",", " "),
                      f"{r['setup_s']:.2f}", f"{r['solve_s']:.2f}", str(r["iterations"]),
                      f"{r['true_rel_residual']:.2e}", f"{r['hierarchy_bytes'] * mb:.0f}",
                      f"{r['setup_rss_increase_bytes'] * mb:.0f}",
                      f"{r['peak_rss_bytes'] * mb:.0f}",
                      f"{r['x_rel_diff_from_fluxmap']:.1e}"))
    w = [max(len(ln[i]) for ln in lines) for i in range(len(head))]
    print(f"\n{fx['order'].upper()} h {args.h} mm: {fx['unknowns']} unknowns, "
          f"{fx['nnz_full']} stored entries (full)")
    for ln in lines:
        print(" | ".join(c.ljust(w[i]) if i == 0 else c.rjust(w[i]) for i, c in enumerate(ln)))
    OUT.mkdir(parents=True, exist_ok=True)
    path = OUT / f"petsc_gamg_{args.order}.json"
    path.write_text(json.dumps({"order": args.order, "h_mm": args.h,
                                "command": " ".join(sys.argv), "runs": rows}, indent=1) + "\n")
    print(f"wrote {path.relative_to(ROOT)}")
    if not args.keep_export:
        for f in export.glob("*"):
            f.unlink()
        export.rmdir()


if __name__ == "__main__":
    main()
