#!/usr/bin/env python3
"""Compare fluxmap's CARE/LQR (src/blimp/control) with python-control on the same matrices.

Run from the repository root:  python3 validation/lqr_check.py

Builds and runs `cargo run --release --example care_dump`, which prints A, B, Q, R and
fluxmap's P and K for a scalar, the double integrator, a 4-mass spring chain, two seeded
random open-loop-unstable systems and the blimp-like longitudinal model of SPEC §5 (its
matrices are derived in validation/tools/care_dump.rs). For each system python-control's
`lqr(A, B, Q, R)` and `care(A, B, Q, R)` (the 'scipy' method: no slycot in the venv) give the
reference K and P; the script reports the relative Frobenius differences of K and P, the
largest element-wise relative difference, both sides' CARE relative residuals computed here in
numpy with the same formula, and the largest closed-loop eigenvalue difference.

Uses validation/.venv (python-control is pinned in validation/requirements.txt). Writes
validation/results/lqr_check.json; exits non-zero if any K or P differs by more than 1e-8.
"""
import json
import pathlib
import subprocess
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import magpylib_compare as mc  # noqa: E402

TOLERANCE = 1e-8


def residual(np, a, b, q, r, p):
    """‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_F / (2‖PA‖_F + ‖PBR⁻¹BᵀP‖_F + ‖Q‖_F), as in care.rs."""
    pgp = p @ b @ np.linalg.solve(r, b.T) @ p
    res = a.T @ p + p @ a - pgp + q
    return float(np.linalg.norm(res) / (2 * np.linalg.norm(p @ a) + np.linalg.norm(pgp) + np.linalg.norm(q)))


def rel(np, x, ref):
    return float(np.linalg.norm(x - ref) / np.linalg.norm(ref))


def elementwise(np, x, ref):
    scale = np.maximum(np.abs(ref), 1e-300)
    big = np.abs(ref) > 1e-12 * np.abs(ref).max()
    return float((np.abs(x - ref) / scale)[big].max())


def eig_distance(np, ours, ref):
    """Largest distance from each of our closed-loop eigenvalues to the nearest reference one."""
    ref = list(ref)
    worst = 0.0
    for z in ours:
        i = int(np.argmin([abs(z - w) for w in ref]))
        worst = max(worst, abs(z - ref[i]) / max(abs(ref[i]), 1.0))
        ref.pop(i)
    return float(worst)


def main():
    mc.ensure_venv()
    import control
    import numpy as np

    out = subprocess.run(["cargo", "run", "--release", "--quiet", "--example", "care_dump"],
                         cwd=mc.ROOT, check=True, capture_output=True, text=True).stdout
    systems = json.loads(out)
    rows = []
    for s in systems:
        a, b, q, r, p, k = (np.array(s[key], dtype=float) for key in ("A", "B", "Q", "R", "P", "K"))
        k_ref, p_ref, e_ref = control.lqr(a, b, q, r, method="scipy")
        x_care, _, g_care = control.care(a, b, q, r, method="scipy")
        ours_eig = np.array([complex(re, im) for re, im in s["closed_loop_eigenvalues"]])
        rows.append({
            "name": s["name"],
            "n": a.shape[0],
            "m": b.shape[1],
            "K_rel_diff_lqr": rel(np, k, k_ref),
            "P_rel_diff_lqr": rel(np, p, p_ref),
            "K_rel_diff_care": rel(np, k, g_care),
            "P_rel_diff_care": rel(np, p, x_care),
            "K_max_elementwise_rel_diff": elementwise(np, k, k_ref),
            "P_max_elementwise_rel_diff": elementwise(np, p, p_ref),
            "residual_fluxmap": residual(np, a, b, q, r, p),
            "residual_python_control": residual(np, a, b, q, r, p_ref),
            "residual_fluxmap_reported": s["relative_residual"],
            "closed_loop_eig_max_diff": eig_distance(np, ours_eig, e_ref),
            "sign_iterations": s["sign_iterations"],
            "newton_steps": s["newton_steps"],
            "K": s["K"],
        })
    summary = {
        "max_K_rel_diff": max(max(r_["K_rel_diff_lqr"], r_["K_rel_diff_care"]) for r_ in rows),
        "max_P_rel_diff": max(max(r_["P_rel_diff_lqr"], r_["P_rel_diff_care"]) for r_ in rows),
        "max_residual_fluxmap": max(r_["residual_fluxmap"] for r_ in rows),
        "max_residual_python_control": max(r_["residual_python_control"] for r_ in rows),
        "tolerance": TOLERANCE,
    }
    result = {
        "peer": f"python-control {control.__version__} (method='scipy'), numpy {np.__version__}",
        "command": "python3 validation/lqr_check.py",
        "summary": summary,
        "systems": rows,
    }
    mc.OUT.mkdir(parents=True, exist_ok=True)
    (mc.OUT / "lqr_check.json").write_text(json.dumps(result, indent=2) + "\n")

    print(f"| system | n×m | ‖ΔK‖/‖K‖ | ‖ΔP‖/‖P‖ | max elem. ΔK | residual fluxmap | residual python-control |")
    print("|---|---|---|---|---|---|---|")
    for r_ in rows:
        print(f"| {r_['name']} | {r_['n']}×{r_['m']} | {r_['K_rel_diff_lqr']:.1e} | {r_['P_rel_diff_lqr']:.1e} | "
              f"{r_['K_max_elementwise_rel_diff']:.1e} | {r_['residual_fluxmap']:.1e} | {r_['residual_python_control']:.1e} |")
    print(json.dumps(summary, indent=2))
    if summary["max_K_rel_diff"] > TOLERANCE or summary["max_P_rel_diff"] > TOLERANCE:
        sys.exit("fluxmap's LQR differs from python-control beyond the tolerance")


if __name__ == "__main__":
    main()
