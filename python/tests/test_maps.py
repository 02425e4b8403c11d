"""Field maps: write (same file content as `fluxmap fieldmap`), open, sample, off-grid."""
import numpy as np
import pytest

import fluxmap


def test_write_map_equals_cli_fieldmap(root, cli, tmp_path):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    s = fluxmap.write_map(m, tmp_path / "py.h5", (-2, 2, 5), (-1, 1, 3), (-12, 12, 9))
    assert s["shape"] == [5, 3, 9] and s["points"] == 135
    cli("fieldmap", root / "fields/fcc-hh.toml", "--x", "-2:2:5", "--y", "-1:1:3",
        "--z=-12:12:9", "--out", tmp_path / "cli.h5")
    a, b = fluxmap.open_map(tmp_path / "py.h5"), fluxmap.open_map(tmp_path / "cli.h5")
    assert np.array_equal(a.B, b.B)
    assert a.source_toml == b.source_toml == (root / "fields/fcc-hh.toml").read_text()
    assert a.shape == (5, 3, 9)
    x, y, z = a.axes
    assert x.tolist() == [-2, -1, 0, 1, 2] and len(z) == 9
    # the node values are the model's
    nodes = np.array([[xi, yj, zk] for xi in x for yj in y for zk in z])
    assert np.array_equal(a.B.reshape(-1, 3), m.field(nodes))
    # an output in a missing directory is refused before any work
    with pytest.raises(fluxmap.FluxmapError, match="no/such"):
        fluxmap.write_map(m, tmp_path / "no/such/m.h5", (-2, 2, 5), (-1, 1, 3), (-12, 12, 9))
    with pytest.raises(ValueError, match="x = "):
        fluxmap.write_map(m, tmp_path / "b.h5", (2, -2, 5), (-1, 1, 3), (-12, 12, 9))


def test_sample_inside_and_off_grid(root, tmp_path):
    m = fluxmap.load_sources(root / "fields/fcc-hh.toml")
    fluxmap.write_map(m, tmp_path / "m.h5", (-3, 3, 25), (-3, 3, 25), (-3, 3, 25))
    fm = fluxmap.open_map(tmp_path / "m.h5")
    rng = np.random.default_rng(4)
    pts = rng.uniform(-2.5, 2.5, size=(2000, 3))
    b, j = fm.sample(pts)
    b0, j0 = m.field_and_jacobian(pts)
    assert np.max(np.abs(b - b0)) < 1e-6 * 4
    bl = fm.field(pts, method="trilinear")
    assert np.max(np.abs(bl - b0)) < 1e-3
    assert fm.contains(np.array([[0.0, 0, 0], [4.0, 0, 0]])).tolist() == [True, False]
    with pytest.raises(fluxmap.FluxmapError, match="outside the map grid"):
        fm.sample(np.array([[0.0, 0.0, 0.0], [3.5, 0.0, 0.0]]))
    with pytest.raises(fluxmap.FluxmapError, match="outside the map grid"):
        fm.field(np.vstack([pts, [[0.0, 0.0, 9.0]]]))  # parallel path too
    with pytest.raises(ValueError, match="method"):
        fm.field(pts, method="cubic")
    with pytest.raises(fluxmap.FluxmapError):
        fluxmap.open_map(tmp_path / "missing.h5")
