"""Type stubs of the extension module ``fluxmap._fluxmap`` (PyO3, stable ABI).

Units SI; field sources and maps in the FCC frame (origin at the IP, z along the beam, y up).
Point arguments: float64, C-contiguous, shape ``(n, 3)`` (``(n, 2)`` for 2-D models) or one
point ``(3,)``; finite, |coordinate| ≤ ``MAX_COORD_M``. Lists/tuples are converted with
``numpy.asarray(x, dtype=float64)``. Bad arrays raise TypeError (dtype) or ValueError.
"""
from __future__ import annotations

import os
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

PathLike = Union[str, os.PathLike]
Vec3 = Sequence[float]
Points = Union[npt.NDArray[np.float64], Sequence[Sequence[float]], Sequence[float]]
F64 = npt.NDArray[np.float64]
Bool = npt.NDArray[np.bool_]
AxisSpec = Tuple[float, float, int]

MU0: float
"""μ0 = 4π·10⁻⁷ H/m exactly (SPEC §1)."""
MAX_COORD_M: float
"""Largest accepted coordinate magnitude of an input point (m)."""
__version__: str

class FluxmapError(ValueError):
    """An error of the library; the message is its error chain (file, line, key, point)."""

class SourceModel:
    """A superposition of field sources (solenoids, loops, polylines, dipoles, cuboid,
    cylinder and sphere magnets, uniform)."""

    @staticmethod
    def from_toml(text: str, origin: str = "<string>") -> SourceModel:
        """Parse source-file TOML text (``fields/*.toml`` schema)."""
    @property
    def toml(self) -> str:
        """The model's source-file text (what ``write_map`` records as ``source_toml``)."""
    @property
    def counts(self) -> Dict[str, Any]:
        """Numbers of solenoids, loops, polylines, dipoles, cuboids, cylinders, spheres and the
        uniform field (T)."""
    def field(self, points: Points) -> F64:
        """B (T) at ``points`` (m): ``(n, 3)`` → ``(n, 3)``, ``(3,)`` → ``(3,)``."""
    @overload
    def field_and_jacobian(self, points: Points, on_source: Literal[False] = False) -> Tuple[F64, F64]: ...
    @overload
    def field_and_jacobian(self, points: Points, on_source: Literal[True]) -> Tuple[F64, F64, Bool]: ...
    def field_and_jacobian(self, points: Points, on_source: bool = False) -> Any:
        """``(B, J)``: B ``(n, 3)`` T, J ``(n, 3, 3)`` T/m with ``J[k, i, j] = ∂B_i/∂x_j``; with
        ``on_source=True`` also bool ``(n,)``: the point lies on a wire, dipole or magnet edge (B and J
        there hold the other sources only)."""
    def h_field(self, points: Points) -> F64:
        """H (A/m) at ``points`` (m): B/μ0 − M, M = J/μ0 of the magnets containing a point
        (surface counts as inside); B/μ0 outside every magnet."""
    def __add__(self, other: SourceModel) -> SourceModel: ...

def load_sources(path: PathLike) -> SourceModel:
    """Read a source file (``fields/*.toml``)."""

def solenoid(
    center: Vec3,
    axis: Vec3,
    inner_radius: float,
    outer_radius: float,
    length: float,
    current_density: Optional[float] = None,
    central_field: Optional[float] = None,
    name: Optional[str] = None,
) -> SourceModel:
    """Thick solenoid: radii and length in m, centre in m (FCC), axis any direction;
    ``current_density`` A/m² (positive counter-clockwise seen from the axis tip) or the
    ``central_field`` (T) it gives alone at its centre — exactly one."""

def loop(center: Vec3, axis: Vec3, radius: float, current: float, name: Optional[str] = None) -> SourceModel:
    """Circular filament loop: centre (m), axis, radius (m), current (A)."""

def polyline(points: Sequence[Vec3], current: float, closed: bool = False, name: Optional[str] = None) -> SourceModel:
    """Straight filament segments through ``points`` (m), current (A) from the first on."""

def dipole(position: Vec3, moment: Vec3, name: Optional[str] = None) -> SourceModel:
    """Point dipole: position (m), moment (A·m²)."""

Rotation = Sequence[Sequence[float]]

def cuboid(
    position: Vec3,
    dimensions: Vec3,
    polarization: Vec3,
    rotation: Optional[Rotation] = None,
    quaternion: Optional[Sequence[float]] = None,
    name: Optional[str] = None,
) -> SourceModel:
    """Cuboid magnet: centre (m, FCC), full sides (m) along local x, y, z, polarization
    J = μ0·M (T, local frame); ``rotation`` (rows of R, local → FCC) or ``quaternion``
    ``[w, x, y, z]``, default identity."""

def cylinder(
    position: Vec3,
    diameter: float,
    height: float,
    polarization: Vec3,
    rotation: Optional[Rotation] = None,
    quaternion: Optional[Sequence[float]] = None,
    name: Optional[str] = None,
) -> SourceModel:
    """Solid cylinder magnet: centre (m), diameter and height (m, axis = local z),
    polarization (T, local frame; axial and diametral parts); orientation as ``cuboid``."""

def sphere(
    position: Vec3,
    diameter: float,
    polarization: Vec3,
    rotation: Optional[Rotation] = None,
    quaternion: Optional[Sequence[float]] = None,
    name: Optional[str] = None,
) -> SourceModel:
    """Sphere magnet: centre (m), diameter (m), polarization (T, local frame)."""

def uniform(field: Vec3) -> SourceModel:
    """Uniform background field (T)."""

def write_map(
    sources: SourceModel,
    out: PathLike,
    x: AxisSpec,
    y: AxisSpec,
    z: AxisSpec,
    vtk: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """Write the SPEC §6 map of ``sources`` on the grid ``x, y, z`` = ``(start, stop, n)`` (m)
    to ``out`` (HDF5) and optionally a ``.vti``; returns the ``fluxmap fieldmap --json``
    summary."""

class FieldMap:
    """A field map in memory; interpolation ``"tricubic"`` (default) or ``"trilinear"``."""

    def field(self, points: Points, method: str = "tricubic") -> F64:
        """B (T) at ``points`` (m); off-grid points raise FluxmapError."""
    def sample(self, points: Points, method: str = "tricubic", on_source: bool = False) -> Any:
        """``(B, J)`` (T, T/m) at ``points``, ``(B, J, on_source)`` with ``on_source=True``."""
    def contains(self, points: Points) -> Bool:
        """Whether each point lies in the grid box."""
    @property
    def axes(self) -> Tuple[F64, F64, F64]:
        """Grid coordinates x, y, z (m)."""
    @property
    def shape(self) -> Tuple[int, int, int]: ...
    @property
    def B(self) -> F64:
        """B at the nodes, ``(nx, ny, nz, 3)`` (T)."""
    @property
    def source_toml(self) -> str: ...
    @property
    def units(self) -> str: ...
    @property
    def fluxmap_version(self) -> str: ...

def open_map(path: PathLike) -> FieldMap:
    """Read a SPEC §6 field map (HDF5)."""

class Fem2dSolution:
    """A solved 2-D model; coordinates (x, y) planar or (r, z) axisymmetric, m."""

    def field(self, points: Points) -> F64:
        """B (T) at ``points`` ``(n, 2)``: (B_x, B_y) or (B_r, B_z); outside the mesh raises."""
    def force_torque(self, regions: Union[str, Sequence[str]], about: Tuple[float, float] = (0.0, 0.0)) -> Dict[str, Any]:
        """Force (N) and torque (N·m about ``about``) on the regions (Maxwell stress)."""
    @property
    def energy_j(self) -> float: ...
    @property
    def dofs(self) -> int: ...
    @property
    def nodes(self) -> int: ...
    @property
    def newton_iterations(self) -> int: ...

def solve_fem2d(model: PathLike, order: Optional[int] = None, refine: float = 1.0) -> Fem2dSolution:
    """Mesh and solve a 2-D model file (``meshes/*.toml``)."""

class TorqueSweepRun:
    """A finished 3-D torque sweep held for ``dipole_fit``."""

    def rows(self) -> Dict[str, F64]:
        """Columns field_T, r_m_mm, l_m_mm, theta_deg, tau_magnet_Nm, tau_cover_Nm,
        tau_total_Nm, tau_total_mxb_Nm."""
    def geometries(self) -> List[Dict[str, Any]]: ...
    @property
    def origin(self) -> str: ...

def torque_sweep(
    motor: PathLike,
    fields: Optional[Sequence[float]] = None,
    angles: Optional[str] = None,
    r_m_mm: Optional[Sequence[float]] = None,
    l_m_mm: Optional[Sequence[float]] = None,
    order: Optional[int] = None,
    mesh_size_mm: Optional[float] = None,
    tolerance: float = 1e-6,
    solver: str = "auto",
) -> TorqueSweepRun:
    """3-D torque sweep of a motor file (``fluxmap torque-sweep``), in memory."""

def dipole_fit(
    sweep: Union[PathLike, TorqueSweepRun],
    field: Optional[float] = None,
    method: str = "both",
    fit_offset: bool = True,
    r_m_mm: Optional[float] = None,
    l_m_mm: Optional[float] = None,
) -> Dict[str, Any]:
    """Dipole fit of a sweep (``fluxmap dipole-fit``); the dict behind ``DipoleFitResult``."""

def analyze_vehicle(path: PathLike) -> Dict[str, Any]:
    """``fluxmap blimp analyze`` of a vehicle file, as a dict (SI units)."""

def fly_scenario(scenario: PathLike, map: Optional[PathLike] = None) -> Dict[str, Any]:
    """One scenario flight (``fluxmap simulate``); the dict behind ``Flight``."""
