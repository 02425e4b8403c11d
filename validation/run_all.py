#!/usr/bin/env python3
"""Run every peer validation of issues 2-5 and store the numbers in validation/results/.

Run from the repository root:  python3 validation/run_all.py [--bench] [--fem3d]

1. magpylib vs fluxmap at random points (magpylib_compare.py), and the permanent magnets
   (magnets_vs_magpylib.py);
2. the default cavern map (`fluxmap fieldmap`) and a disturbance map of it opened and
   checked with h5py (check_h5py.py: SPEC §6 layout, |B| = Bmag, div B = 0, curl B = 0
   outside windings, curl B = μ0 J inside);
3. with --bench, the side-by-side speed comparison (bench_vs_magpylib.py) and the 2-D FEM
   comparison with scikit-fem (skfem_compare.py: the same round-conductor problem on the same
   meshes, solutions equal to round-off, errors against the exact field and time to an equal
   error; about 10 minutes);
4. the CARE/LQR solver of the blimp controllers against python-control (lqr_check.py, seconds);
5. with --fem3d, the NGSolve peer of the 3-D motor torque sweep (ngsolve_motor.py, its own venv
   validation/.venv-ngsolve; tens of minutes, see validation/fem3d.md#ngsolve-peer).

Creates validation/.venv on first use (pip, PyPI). Exits non-zero if any check fails.
"""
import pathlib
import subprocess
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import magpylib_compare as mc  # noqa: E402


def main():
    mc.ensure_venv()
    py = sys.executable
    here = mc.ROOT / "validation"
    subprocess.check_call([py, str(here / "magpylib_compare.py")])
    subprocess.check_call([py, str(here / "magnets_vs_magpylib.py")])
    binary = mc.fluxmap_binary()
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        subprocess.check_call([binary, "fieldmap", "--out", str(work / "cavern.h5")])
        subprocess.check_call([binary, "disturbance", "--map", str(work / "cavern.h5"), "--moment", "1,0,1",
                               "--attitude", "0,0,90", "--out", str(work / "dist.h5")])
        log = []
        for name in ("cavern.h5", "dist.h5"):
            r = subprocess.run([py, str(here / "check_h5py.py"), str(work / name)], capture_output=True, text=True)
            log.append(r.stdout)
            print(r.stdout)
            if r.returncode != 0:
                sys.exit(f"h5py check failed on {name}")
    mc.OUT.mkdir(parents=True, exist_ok=True)
    (mc.OUT / "h5py_check.txt").write_text("\n".join(log).replace(str(work), "<tmp>"))
    if "--bench" in sys.argv:
        subprocess.check_call([py, str(here / "bench_vs_magpylib.py")])
        subprocess.check_call([py, str(here / "skfem_compare.py")])
    subprocess.check_call([py, str(here / "lqr_check.py")])
    if "--fem3d" in sys.argv:
        subprocess.check_call([sys.executable, str(here / "ngsolve_motor.py")])


if __name__ == "__main__":
    main()
