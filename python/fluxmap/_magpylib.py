"""Conversion of magpylib sources into a fluxmap :class:`~fluxmap.SourceModel`.

magpylib is an optional import: it is needed only to have magpylib objects in the first
place; this module reads their attributes (``position``, ``orientation``, ``current``,
``diameter``, ``vertices``, ``moment``) and never imports magpylib itself, except to check
its version.
"""
from __future__ import annotations

from typing import Any, Callable, Dict, List

import numpy as np

from ._fluxmap import FluxmapError, SourceModel, cuboid, cylinder, dipole, polyline, sphere
from ._fluxmap import loop as _loop

# magpylib magnet kinds fluxmap has no source for. Each raises a TypeError naming the kind.
_MAGNET_KINDS = ("CylinderSegment", "Tetrahedron", "TriangularMesh")


def _pose(obj: Any):
    """The single position (m) and rotation of `obj`; a path of several poses is refused."""
    pos = np.asarray(obj.position, dtype=np.float64).reshape(-1, 3)
    rot = obj.orientation
    n_rot = len(rot) if not rot.single else 1
    if len(pos) != 1 or n_rot != 1:
        raise ValueError(
            f"from_magpylib: {type(obj).__name__} has a path of {max(len(pos), n_rot)} poses; fluxmap sources are static "
            "(convert one pose, e.g. a copy with its path reset)"
        )
    if not rot.single:
        rot = rot[0]
    return pos[0], rot


def _circle(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    axis = rot.apply([0.0, 0.0, 1.0])
    return _loop(pos.tolist(), axis.tolist(), float(obj.diameter) / 2.0, float(obj.current))


def _polyline(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    verts = rot.apply(np.asarray(obj.vertices, dtype=np.float64).reshape(-1, 3)) + pos
    closed = len(verts) > 2 and np.array_equal(verts[0], verts[-1])
    if closed:
        verts = verts[:-1]
    return polyline(verts.tolist(), float(obj.current), closed)


def _dipole(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    m = rot.apply(np.asarray(obj.moment, dtype=np.float64).reshape(3))
    return dipole(pos.tolist(), m.tolist())


def _polarization(obj: Any) -> List[float]:
    # magpylib >= 5 gives either; `polarization` (T, local frame) is J = μ0·M with its
    # CODATA μ0, so it is read directly: a magnet's field depends on J alone.
    j = getattr(obj, "polarization", None)
    if j is None:
        raise ValueError(f"from_magpylib: {type(obj).__name__} has no polarization set")
    return np.asarray(j, dtype=np.float64).reshape(3).tolist()


def _cuboid(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    dims = np.asarray(obj.dimension, dtype=np.float64).reshape(3)
    return cuboid(pos.tolist(), dims.tolist(), _polarization(obj), rotation=rot.as_matrix().tolist())


def _cylinder(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    d, h = np.asarray(obj.dimension, dtype=np.float64).reshape(2)
    return cylinder(pos.tolist(), float(d), float(h), _polarization(obj), rotation=rot.as_matrix().tolist())


def _sphere(obj: Any) -> SourceModel:
    pos, rot = _pose(obj)
    return sphere(pos.tolist(), float(obj.diameter), _polarization(obj), rotation=rot.as_matrix().tolist())


# magpylib class name -> converter. ("Loop" and "Line" are magpylib 4's names of Circle and
# Polyline.)
_CONVERTERS: Dict[str, Callable[[Any], SourceModel]] = {
    "Circle": _circle,
    "Loop": _circle,
    "Polyline": _polyline,
    "Line": _polyline,
    "Dipole": _dipole,
    "Cuboid": _cuboid,
    "Cylinder": _cylinder,
    "Sphere": _sphere,
}


_SUPPORTED = "Circle, Polyline, Dipole, Cuboid, Cylinder, Sphere, Collection"


def _check_version() -> None:
    try:
        import magpylib
    except ImportError:  # an object that quacks like magpylib's without magpylib: fine
        return
    major = int(str(magpylib.__version__).split(".")[0])
    if major < 5:
        raise TypeError(
            f"from_magpylib needs magpylib >= 5 (SI units: m, A, A·m², T); found "
            f"{magpylib.__version__}, whose positions are in mm"
        )


def _leaves(obj: Any, out: List[Any]) -> None:
    if isinstance(obj, (list, tuple)):
        for o in obj:
            _leaves(o, out)
    elif type(obj).__name__ == "Collection" or hasattr(obj, "sources_all"):
        # A collection's children carry absolute poses (moving a collection moves them).
        for o in obj.sources_all:
            out.append(o)
    else:
        out.append(obj)


def from_magpylib(obj: Any) -> SourceModel:
    """Convert a magpylib source, a ``magpylib.Collection`` or a list of them into a
    :class:`~fluxmap.SourceModel` (magpylib >= 5, whose units are SI like fluxmap's).

    Converted: ``current.Circle`` (→ ``loop``: centre = position, axis = orientation·ẑ,
    radius = diameter/2, same current sign), ``current.Polyline`` (→ ``polyline``: vertices
    rotated and shifted into the global frame; a last vertex equal to the first closes it),
    ``misc.Dipole`` (→ ``dipole``: moment rotated into the global frame), the magnets
    ``magnet.Cuboid``, ``magnet.Cylinder`` and ``magnet.Sphere`` (→ ``cuboid``, ``cylinder``,
    ``sphere``: same dimensions, polarization in the local frame, orientation as ``rotation``)
    and collections of them (every source in ``sources_all``, at its absolute pose). Objects
    with a path of several poses are refused (``ValueError``); other kinds
    (``CylinderSegment``, ``Tetrahedron``, ``TriangularMesh``, …) raise ``TypeError`` naming
    the kind.

    μ0 convention: magpylib evaluates current and dipole fields with the measured CODATA μ0
    (``magpylib.mu_0`` = 1.25663706…e-6 H/m), fluxmap with the defined 4π·10⁻⁷ H/m (SPEC §1).
    The conversion keeps the physical sources (currents, moments), so the fields differ by
    the ratio of the two, about 5.5·10⁻¹⁰ relative:
    ``obj.getB(p) ≈ from_magpylib(obj).field(p) * magpylib.mu_0 / fluxmap.MU0``.
    A magnet's B depends on its polarization J (T) alone, so magnets agree without that
    factor; only their H = B/μ0 − M carries each library's μ0.
    """
    _check_version()
    leaves: List[Any] = []
    _leaves(obj, leaves)
    if not leaves:
        raise ValueError("from_magpylib: no sources to convert (an empty collection?)")
    parts = []
    for o in leaves:
        kind = type(o).__name__
        conv = _CONVERTERS.get(kind)
        if conv is None:
            if kind in _MAGNET_KINDS:
                raise TypeError(
                    f"from_magpylib: magpylib {kind} has no fluxmap magnet source "
                    f"(supported: {_SUPPORTED})"
                )
            raise TypeError(f"from_magpylib: cannot convert a {kind} (supported: {_SUPPORTED})")
        parts.append(conv(o))
    if len(parts) == 1:
        return parts[0]
    try:
        return SourceModel.from_toml("\n".join(p.toml for p in parts), "<from_magpylib>")
    except FluxmapError as e:  # pragma: no cover - each part was valid on its own
        raise FluxmapError(f"from_magpylib: {e}") from e
