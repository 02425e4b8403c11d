"""Sources and fields: constructors, TOML loading, B and J, bit for bit against the CLI,
and the checks at the boundary."""
import io
import threading

import numpy as np
import pytest

import fluxmap


def probe_csv(text):
    data = np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1)
    return data[:, 3:6], data[:, 6:15].reshape(-1, 3, 3), data[:, 15].astype(bool)


def cavern_points(n, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform([-15, -15, -33], [15, 15, 33], size=(n, 3))


def test_fcc_hh_equals_cli_probe_bit_for_bit(root, cli, tmp_path):
    pts = cavern_points(2000)
    pts[0] = [0.0, 0.0, 0.0]
    pts[1] = [5.7, 0.0, 3.0]  # inside the main winding
    f = tmp_path / "points.csv"
    # repr() is the shortest round-trip form: the CLI reads exactly these doubles.
    f.write_text("x_m,y_m,z_m\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in pts.tolist()))
    b_cli, j_cli, on_cli = probe_csv(cli("probe", root / "fields/fcc-hh.toml", "--points", f))
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    b, j, on = m.field_and_jacobian(pts, on_source=True)
    # The probe CSV prints shortest round-trip floats: equality is bit for bit.
    assert np.array_equal(b, b_cli)
    assert np.array_equal(j, j_cli)
    assert np.array_equal(on, on_cli)
    assert np.array_equal(m.field(pts), b)
    assert b[0, 2] == pytest.approx(4.0820518557724075, abs=0)


def test_every_kind_equals_its_source_file(root, cli, tmp_path):
    parts = [
        fluxmap.solenoid([0.1, 0.2, 0.3], [0, 1, 1], 0.5, 0.7, 1.2, current_density=1e6, name="s"),
        fluxmap.solenoid([0, 0, 2], [0, 0, 1], 0.5, 0.7, 1.2, central_field=0.5),
        fluxmap.loop([0.3, -0.2, 0.1], [1, 0, 0], 0.8, 2e3),
        fluxmap.polyline([[0, 0, 0], [1, 0, 0], [1, 1, 0]], 500.0, closed=True),
        fluxmap.dipole([0.5, 0.5, -1.0], [1.0, 2.0, 3.0]),
        fluxmap.cuboid([0.2, -0.3, 0.1], [0.1, 0.2, 0.05], [0.3, 0.0, 1.2], name="block"),
        fluxmap.cylinder([-0.3, 0.1, 0.0], 0.1, 0.04, [1.0, 0.2, 0.5], quaternion=[0.9, 0.1, -0.3, 0.2]),
        fluxmap.sphere([0.0, 0.4, -0.2], 0.08, [0.0, 1.1, 0.0],
                       rotation=[[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
        fluxmap.uniform([1e-3, 0, 2e-3]),
    ]
    model = parts[0]
    for p in parts[1:]:
        model = model + p
    assert model.counts["solenoids"] == 2 and model.counts["polylines"] == 1
    assert (model.counts["cuboids"], model.counts["cylinders"], model.counts["spheres"]) == (1, 1, 1)
    src = tmp_path / "model.toml"
    src.write_text(model.toml)
    pts = cavern_points(300, seed=2) / 10
    f = tmp_path / "p.csv"
    f.write_text("x_m,y_m,z_m\n" + "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in pts.tolist()))
    b_cli, j_cli, _ = probe_csv(cli("probe", src, "--points", f))
    b, j = model.field_and_jacobian(pts)
    assert np.array_equal(b, b_cli) and np.array_equal(j, j_cli)
    again = fluxmap.SourceModel.from_toml(model.toml)
    assert np.array_equal(again.field(pts), b)
    # superposition: the sum of the parts, to round-off
    total = sum(p.field(pts) for p in parts)
    assert np.allclose(total, b, rtol=1e-12, atol=1e-15)


def test_one_point_shapes_and_lists(root):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    b1, j1 = m.field_and_jacobian(np.array([0.5, 1.0, 1.5]))
    assert b1.shape == (3,) and j1.shape == (3, 3)
    b2, j2 = m.field_and_jacobian([[0.5, 1, 1.5]])
    assert b2.shape == (1, 3) and j2.shape == (1, 3, 3)
    assert np.array_equal(b1, b2[0]) and np.array_equal(j1, j2[0])
    assert m.field(np.zeros((0, 3))).shape == (0, 3)
    # J[i, j] = dB_i/dx_j against central differences
    h = 1e-4
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        d = (m.field(np.array([0.5, 1, 1.5]) + e) - m.field(np.array([0.5, 1, 1.5]) - e)) / (2 * h)
        assert np.allclose(j1[:, k], d, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize(
    "bad, exc, text",
    [
        (np.zeros((4, 3), dtype=np.float32), TypeError, "dtype float64"),
        (np.zeros((4, 3), dtype=np.int64), TypeError, "dtype float64"),
        (np.zeros((4, 2)), ValueError, "shape (n, 3)"),
        (np.zeros((2, 3, 3)), ValueError, "shape (n, 3)"),
        (np.zeros((4, 6))[:, ::2], ValueError, "C-contiguous"),
        (np.asfortranarray(np.ones((4, 3))), ValueError, "C-contiguous"),
        (np.array([[0.0, np.nan, 0.0]]), ValueError, "not finite"),
        (np.array([[0.0, 0.0, np.inf]]), ValueError, "not finite"),
        (np.array([[2e6, 0.0, 0.0]]), ValueError, "beyond"),
        (np.zeros((4, 3)).astype(">f8"), TypeError, "dtype float64"),
        ("abc", TypeError, "float64"),
    ],
)
def test_bad_points_raise_clear_errors(root, bad, exc, text):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    with pytest.raises(exc, match=None) as e:
        m.field_and_jacobian(bad)
    assert text in str(e.value)


def test_library_errors_carry_the_message(tmp_path):
    with pytest.raises(fluxmap.FluxmapError, match="inner_radius 2 must be < outer_radius 1"):
        fluxmap.solenoid([0, 0, 0], [0, 0, 1], 2.0, 1.0, 1.0, current_density=1.0)
    with pytest.raises(fluxmap.FluxmapError, match="exactly one of"):
        fluxmap.solenoid([0, 0, 0], [0, 0, 1], 1.0, 2.0, 1.0)
    with pytest.raises(fluxmap.FluxmapError, match="position"):
        fluxmap.dipole([float("nan"), 0, 0], [0, 0, 1])
    with pytest.raises(fluxmap.FluxmapError, match="axis has zero length"):
        fluxmap.loop([0, 0, 0], [0, 0, 0], 1.0, 1.0)
    with pytest.raises(fluxmap.FluxmapError, match="zero-length segment"):
        fluxmap.polyline([[0, 0, 0], [0, 0, 0]], 1.0)
    bad = tmp_path / "bad.toml"
    bad.write_text("[[loop]]\ncenter = [0, 0, 0]\naxis = [0, 0, 1]\nradius = -1.0\ncurrent = 1.0\n")
    with pytest.raises(fluxmap.FluxmapError, match=r"bad.toml:4: `loop\[0\].radius`"):
        fluxmap.load_sources(bad)
    with pytest.raises(fluxmap.FluxmapError, match="cannot read"):
        fluxmap.load_sources(tmp_path / "missing.toml")
    assert issubclass(fluxmap.FluxmapError, ValueError)


def test_on_source_flag():
    m = fluxmap.dipole([0, 0, 0], [0, 0, 1]) + fluxmap.uniform([0, 0, 1e-3])
    b, _, on = m.field_and_jacobian(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), on_source=True)
    assert on.tolist() == [True, False]
    assert b[0].tolist() == [0.0, 0.0, 1e-3]


def test_threads_run_concurrently_and_agree(root):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    pts = cavern_points(20000, seed=3)
    ref = m.field(pts)
    out = [None] * 4

    def work(i):
        out[i] = m.field(pts)

    ts = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert all(np.array_equal(o, ref) for o in out)


def test_h_field_is_b_over_mu0_minus_m():
    j = np.array([0.2, -0.4, 1.2])
    m = fluxmap.sphere([0.0, 0.0, 0.0], 0.2, j.tolist())
    inside = np.array([[0.01, 0.02, -0.03]])
    outside = np.array([[0.3, 0.1, -0.2]])
    # a uniformly polarized sphere: B = 2J/3 inside, so H = (2J/3 − J)/μ0 = −J/(3μ0)
    assert np.allclose(m.h_field(inside)[0], -j / (3 * fluxmap.MU0), rtol=1e-14, atol=0)
    assert np.array_equal(m.h_field(outside), m.field(outside) / fluxmap.MU0)


def test_magnet_keys_are_checked_by_the_library():
    with pytest.raises(fluxmap.FluxmapError, match="dimensions"):
        fluxmap.cuboid([0, 0, 0], [0.1, -0.2, 0.1], [0, 0, 1])
    with pytest.raises(fluxmap.FluxmapError, match="rotation"):
        fluxmap.sphere([0, 0, 0], 0.1, [0, 0, 1], rotation=[[2.0, 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(fluxmap.FluxmapError, match="quaternion"):
        fluxmap.cylinder([0, 0, 0], 0.1, 0.1, [0, 0, 1], rotation=[[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                         quaternion=[1, 0, 0, 0])
