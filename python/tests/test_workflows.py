"""2-D FEM, torque sweep + dipole fit, blimp analysis and flight: the CLI's numbers."""
import io
import json

import numpy as np
import pytest

import fluxmap


def test_fem2d_samples_and_force_equal_cli(root, cli, tmp_path):
    model = root / "meshes/fcc-hh-axisym.toml"
    out = json.loads(cli("fem2d", model, "--refine=0.3", "--out", tmp_path / "f.h5",
                         "--sample-line", "1,0:1,2:3", "--torque", "main", "--json"))
    rows = np.loadtxt(tmp_path / "f-samples.csv", delimiter=",", skiprows=1, usecols=(3, 4, 5, 6))
    sol = fluxmap.solve_fem2d(model, refine=0.3)
    assert sol.dofs == out["dofs"]
    assert sol.energy_j == out["energy_j"]
    assert np.array_equal(sol.field(np.ascontiguousarray(rows[:, :2])), rows[:, 2:])
    ft = sol.force_torque("main")
    assert list(ft["force_n"]) == out["forces"][0]["force_n"]
    with pytest.raises(fluxmap.FluxmapError, match="outside the mesh"):
        sol.field(np.array([[-1.0, 0.0]]))  # r < 0
    with pytest.raises(fluxmap.FluxmapError, match="unknown region"):
        sol.force_torque("coil")
    # the memory checks of `fluxmap fem2d` hold: refused before meshing
    with pytest.raises(fluxmap.FluxmapError, match="more than the limit"):
        fluxmap.solve_fem2d(model, refine=1e4)
    with pytest.raises(ValueError, match="order must be 1 or 2"):
        fluxmap.solve_fem2d(model, order=3)


def test_torque_sweep_and_dipole_fit_equal_cli(root, cli, tmp_path):
    motor = root / "meshes/motor-cst.toml"
    args = dict(fields=[0.3], angles="0:315:8", r_m_mm=[5.0], l_m_mm=[20.0], order=1, mesh_size_mm=4.0)
    sw = fluxmap.torque_sweep(motor, **args)
    assert sw.theta_deg.tolist() == [0, 45, 90, 135, 180, 225, 270, 315]
    cli("torque-sweep", motor, "--field=0.3", "--angles=0:315:8", "--r-m=5", "--l-m=20",
        "--order=1", "--mesh-size=4", "--out", tmp_path / "s.h5", "--csv", tmp_path / "s.csv")
    rows = np.genfromtxt(tmp_path / "s.csv", delimiter=",", names=True)
    assert np.array_equal(sw.tau_total_n_m, rows["tau_total_Nm"])
    assert np.array_equal(sw.tau_magnet_n_m, rows["tau_magnet_Nm"])
    fit = fluxmap.dipole_fit(sw)
    ref = json.loads(cli("dipole-fit", tmp_path / "s.h5", "--json"))
    assert fit.lsq.m1 == ref["lsq"]["m1"] and fit.lsq.m2 == ref["lsq"]["m2"]
    assert fit.lsq.offset_deg == ref["lsq"]["offset_deg"]
    assert fit.lsq.m1_err == ref["lsq"]["uncertainties"]["m1"]
    assert fit.thesis.m1 == ref["thesis"]["m1"] and fit.thesis.m2 == ref["thesis"]["m2"]
    from_file = fluxmap.dipole_fit(tmp_path / "s.csv", method="lsq", fit_offset=False)
    assert from_file.thesis is None and from_file.lsq.offset_err_deg is None
    assert from_file.fields_t == (0.3,)
    with pytest.raises(fluxmap.FluxmapError):
        fluxmap.dipole_fit(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="method"):
        fluxmap.dipole_fit(sw, method="best")


def test_analyze_vehicle_equals_cli(root, cli):
    a = fluxmap.analyze_vehicle(root / "vehicles/balloon1.toml")
    ref = json.loads(cli("blimp", "analyze", root / "vehicles/balloon1.toml", "--json"))
    for k in ("vehicle", "fluid_mass_kg", "mass_matrix", "excess_weight_n", "trim_n"):
        assert a[k] == ref[k], k
    with pytest.raises(fluxmap.FluxmapError, match="cannot read"):
        fluxmap.analyze_vehicle(root / "vehicles/none.toml")


def test_fly_equals_cli_run_csv(root, cli, tmp_path):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    fluxmap.write_map(m, tmp_path / "small.h5", (-2, 2, 9), (-7, -3, 9), (-32, -28, 9))
    f = fluxmap.fly(root / "scenarios/station-hold.toml", map=tmp_path / "small.h5")
    assert f.t.shape == (1201,) and f.eta.shape == (1201, 6) and f.thrust.shape[0] == 1201
    assert f.saturated.dtype == bool and f.thruster_names
    cli("simulate", root / "scenarios/station-hold.toml", "--map", tmp_path / "small.h5",
        "--out", tmp_path / "run.csv")
    run = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    # every column of the run CSV: t, η, ν, η_d, e, thrusts, magnetic wrench, B at the CV
    ours = np.column_stack([f.t, f.eta, f.nu, f.eta_des, f.error, f.thrust,
                            f.magnetic_wrench_body, f.B_cv_fcc])
    assert run.shape == ours.shape
    assert np.array_equal(run, ours)
    assert f.summary["samples"] == 1201
    with pytest.raises(fluxmap.FluxmapError, match="No such file"):
        fluxmap.fly(root / "scenarios/station-hold.toml", map=tmp_path / "none.h5")
