"""fluxmap.from_magpylib: Circle, Polyline, Dipole and collections agree with magpylib once
its CODATA μ0 is accounted for; Cuboid, Cylinder and Sphere magnets agree directly; other
magnet kinds raise a TypeError naming the kind. Skipped when
magpylib is not installed (.ci/run installs it)."""
import numpy as np
import pytest

import fluxmap

magpy = pytest.importorskip("magpylib")
Rotation = pytest.importorskip("scipy.spatial.transform").Rotation


def rel(a, b):
    return np.max(np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1))


def points(rng, n=500):
    p = rng.uniform(-3, 3, size=(n, 3))
    return p[np.linalg.norm(p, axis=1) > 0.5]


def test_collection_matches_magpylib():
    rng = np.random.default_rng(5)
    rot = Rotation.from_rotvec([0.3, -0.5, 0.2])
    circle = magpy.current.Circle(current=1e3, diameter=1.2, position=(0.2, 0.1, -0.3), orientation=rot)
    poly = magpy.current.Polyline(current=-250.0, vertices=[(0, 0, 0), (1, 0, 0), (1, 1, 0.5)],
                                  position=(0.1, 0, 0), orientation=Rotation.from_rotvec([0, 0.4, 0]))
    square = magpy.current.Polyline(current=80.0, vertices=[(0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1), (0, 0, 1)])
    dip = magpy.misc.Dipole(moment=(1.0, -2.0, 0.5), position=(0.5, -0.5, 0.2), orientation=rot)
    coll = magpy.Collection(circle, poly, magpy.Collection(square, dip))
    coll.move((0.1, 0.2, 0.3))
    model = fluxmap.from_magpylib(coll)
    assert model.counts == {"solenoids": 0, "loops": 1, "polylines": 2, "dipoles": 1, "cuboids": 0,
                            "cylinders": 0, "spheres": 0, "uniform_T": (0.0, 0.0, 0.0)}
    assert "closed = true" in model.toml
    pts = points(rng)
    ratio = magpy.mu_0 / fluxmap.MU0
    b_mp = coll.getB(pts)
    assert rel(model.field(pts) * ratio, b_mp) < 1e-11
    # the raw fields differ by the μ0 convention, 5.5e-10 relative
    assert abs(rel(model.field(pts), b_mp) - abs(ratio - 1)) < 1e-10
    for o in (circle, poly, dip):
        assert rel(fluxmap.from_magpylib(o).field(pts) * ratio, o.getB(pts)) < 1e-11
    assert fluxmap.from_magpylib([circle, dip]).counts["dipoles"] == 1


def away_from(pts, centre, size):
    return pts[np.linalg.norm(pts - centre, axis=1) > size]


def test_magnets_match_magpylib():
    """Magnets: B depends on J alone, so no μ0 factor; agreement away from the surfaces."""
    rng = np.random.default_rng(7)
    rot = Rotation.from_rotvec([0.4, -0.2, 0.7])
    magnets = [
        magpy.magnet.Cuboid(polarization=(0.3, -0.2, 1.2), dimension=(0.2, 0.1, 0.3),
                            position=(0.1, 0.2, -0.1), orientation=rot),
        magpy.magnet.Cylinder(polarization=(0.0, 0.0, 1.1), dimension=(0.2, 0.3), position=(-0.2, 0, 0)),
        magpy.magnet.Cylinder(polarization=(0.9, 0.3, 0.4), dimension=(0.2, 0.1),
                              position=(0.3, -0.1, 0.2), orientation=rot),
        magpy.magnet.Sphere(polarization=(0.1, 1.0, -0.2), diameter=0.25, position=(0, 0.3, 0.3)),
    ]
    pts = rng.uniform(-1.5, 1.5, size=(2000, 3))
    for o in magnets:
        pts = away_from(pts, np.asarray(o.position), 0.5)
    coll = magpy.Collection(*magnets)
    model = fluxmap.from_magpylib(coll)
    assert (model.counts["cuboids"], model.counts["cylinders"], model.counts["spheres"]) == (1, 2, 1)
    # magpylib's diametral cylinder is its least accurate kernel (≈ 3e-10 from an adaptive
    # quadrature), and its cuboid's corner sums lose digits with distance (≈ 2e-12 at five
    # sizes; validation/sources.md); the axial cylinder and the sphere agree to ≈ 1e-14
    tols = [1e-11, 1e-12, 1e-9, 1e-12]
    for o, tol in zip(magnets, tols):
        assert rel(fluxmap.from_magpylib(o).field(pts), o.getB(pts)) < tol, type(o).__name__
    assert rel(model.field(pts), coll.getB(pts)) < 1e-9


@pytest.mark.parametrize("make", [
    lambda: magpy.magnet.CylinderSegment(polarization=(0, 0, 1), dimension=(0.5, 1, 1, 0, 90)),
    lambda: magpy.magnet.Tetrahedron(polarization=(0, 0, 1),
                                     vertices=[(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]),
])
def test_other_magnets_raise_type_error_naming_the_kind(make):
    obj = make()
    with pytest.raises(TypeError, match=type(obj).__name__):
        fluxmap.from_magpylib(obj)
    with pytest.raises(TypeError, match=type(obj).__name__):
        fluxmap.from_magpylib(magpy.Collection(magpy.misc.Dipole(moment=(0, 0, 1)), obj))


def test_paths_and_empty_collections_are_refused():
    d = magpy.misc.Dipole(moment=(0, 0, 1), position=[(0, 0, 0), (1, 0, 0)])
    with pytest.raises(ValueError, match="path of 2 poses"):
        fluxmap.from_magpylib(d)
    with pytest.raises(ValueError, match="no sources"):
        fluxmap.from_magpylib(magpy.Collection())
    with pytest.raises(TypeError, match="str"):
        fluxmap.from_magpylib("circle")
