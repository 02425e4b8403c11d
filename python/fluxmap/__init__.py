"""fluxmap from Python: exact magnetic fields and Jacobians of air-core coil systems, field
maps, 2-D FEM, 3-D motor torque sweeps and dipole fits, and blimp flights.

Everything is computed by the Rust library (the same code as the ``fluxmap`` command, so the
numbers are the CLI's bit for bit); this package only converts arguments and results.

Units are SI everywhere (m, T, T/m, A, A/m², A·m², N, N·m, s, rad unless a name says
``_deg``/``_mm``); μ0 = 4π·10⁻⁷ H/m exactly (:data:`MU0`). Field sources and maps live in the
FCC frame (origin at the interaction point, z along the beam, y up); blimp time series use
NED (north = FCC +z, east = FCC +x, down = FCC −y) and body axes, as the run files do.

Arrays of points must be float64, C-contiguous, of shape ``(n, 3)`` (or ``(3,)`` for one
point, which gives results without the leading axis), with finite coordinates of magnitude
at most :data:`MAX_COORD_M`; lists and tuples are converted with ``numpy.asarray(x,
dtype=float64)``. Violations raise ``TypeError`` (dtype) or ``ValueError`` (shape,
contiguity, values). Errors of the library raise :class:`FluxmapError` (a ``ValueError``)
with the library's message: the file, line and key of a bad input, or the point concerned.

The GIL is released during every computation, and batches of points are evaluated on all
cores (rayon).
"""
from __future__ import annotations

from dataclasses import dataclass, field as _field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from . import _fluxmap
from ._fluxmap import (  # noqa: F401
    MAX_COORD_M,
    MU0,
    Fem2dSolution,
    FieldMap,
    FluxmapError,
    SourceModel,
    TorqueSweepRun,
    analyze_vehicle,
    cuboid,
    cylinder,
    dipole,
    load_sources,
    open_map,
    polyline,
    solenoid,
    solve_fem2d,
    sphere,
    uniform,
    write_map,
)
from ._fluxmap import __version__  # noqa: F401
from ._magpylib import from_magpylib  # noqa: F401

# `loop` is the source kind's name in source files; it is not a Python keyword.
loop = getattr(_fluxmap, "loop")

__all__ = [
    "MAX_COORD_M",
    "MU0",
    "DipoleFit",
    "DipoleFitResult",
    "Fem2dSolution",
    "FieldMap",
    "Flight",
    "FluxmapError",
    "SourceModel",
    "TorqueSweep",
    "TorqueSweepRun",
    "analyze_vehicle",
    "cuboid",
    "cylinder",
    "dipole",
    "dipole_fit",
    "fly",
    "from_magpylib",
    "load_sources",
    "loop",
    "open_map",
    "polyline",
    "solenoid",
    "solve_fem2d",
    "sphere",
    "torque_sweep",
    "uniform",
    "write_map",
]


@dataclass(frozen=True)
class DipoleFit:
    """One fit of the two-dipole motor model τ(θ) = −B m1 cos(θ + δ) + B m2 s(θ) sin θ.

    ``method`` is ``"lsq"`` (least squares, with standard errors) or ``"thesis"`` (the thesis
    procedure of SPEC §4.3, no errors: those fields are None). ``field_t`` is the reference
    (largest) field in T; ``m1`` the rotor moment and ``m2`` the induced cover moment at that
    field (A·m²); ``offset_deg`` the rotor offset δ (degrees); ``flip_width`` the width of the
    smooth flip s(θ) (None for the thesis's hard flip); ``residual_rms_n_m`` in N·m;
    ``equilibrium_deg`` the first stable equilibrium in [0°, 360°); ``per_field`` one dict per
    field of the sweep.
    """

    method: str
    field_t: float
    m1: float
    m2: float
    offset_deg: float
    m1_err: Optional[float]
    m2_err: Optional[float]
    offset_err_deg: Optional[float]
    flip_width: Optional[float]
    flip_width_err: Optional[float]
    residual_rms_n_m: float
    equilibrium_deg: Optional[float]
    per_field: List[Dict[str, Any]] = _field(default_factory=list)


@dataclass(frozen=True)
class DipoleFitResult:
    """Result of :func:`dipole_fit`: the sweep's name, its fields (T, ascending), what
    validation noted, and the least-squares and thesis fits that ran."""

    sweep: str
    fields_t: Tuple[float, ...]
    notes: Tuple[str, ...]
    lsq: Optional[DipoleFit]
    thesis: Optional[DipoleFit]


def _fit(d: Optional[dict]) -> Optional[DipoleFit]:
    return None if d is None else DipoleFit(**d)


def dipole_fit(
    sweep: Any,
    field: Optional[float] = None,
    method: str = "both",
    fit_offset: bool = True,
    r_m_mm: Optional[float] = None,
    l_m_mm: Optional[float] = None,
) -> DipoleFitResult:
    """Fit the motor's equivalent dipoles to a torque sweep (``fluxmap dipole-fit``).

    ``sweep``: a sweep file (bench CSV ``theta_deg,torque_Nm[,B_T]`` or the HDF5/CSV of
    ``fluxmap torque-sweep``) or a :class:`TorqueSweep` from :func:`torque_sweep`. ``field``
    (T) selects one field of a multi-field sweep or gives it to a file without one;
    ``r_m_mm``/``l_m_mm`` select a geometry; ``method``: ``"thesis"``, ``"lsq"`` or
    ``"both"``; ``fit_offset``: fit the rotor offset δ (else held at 0). A least-squares search
    that does not converge raises :class:`FluxmapError`.
    """
    if isinstance(sweep, TorqueSweep):
        sweep = sweep.run
    d = _fluxmap.dipole_fit(sweep, field, method, fit_offset, r_m_mm, l_m_mm)
    return DipoleFitResult(
        sweep=d["sweep"],
        fields_t=tuple(d["fields_t"]),
        notes=tuple(d["notes"]),
        lsq=_fit(d["lsq"]),
        thesis=_fit(d["thesis"]),
    )


@dataclass(frozen=True, eq=False)
class TorqueSweep:
    """A 3-D torque sweep (:func:`torque_sweep`): one row per (geometry, field, angle),
    geometries outer, then fields, then angles. θ in degrees from the field direction +y
    towards +x; torques τ_z in N·m about the motor centre: on the magnet, the cover, the whole
    motor (eggshell Maxwell stress) and the independent ∫M×B check."""

    field_t: np.ndarray
    r_m_mm: np.ndarray
    l_m_mm: np.ndarray
    theta_deg: np.ndarray
    tau_magnet_n_m: np.ndarray
    tau_cover_n_m: np.ndarray
    tau_total_n_m: np.ndarray
    tau_total_mxb_n_m: np.ndarray
    geometries: List[Dict[str, Any]]
    run: TorqueSweepRun


def torque_sweep(
    motor: Any,
    fields: Optional[List[float]] = None,
    angles: Optional[str] = None,
    r_m_mm: Optional[List[float]] = None,
    l_m_mm: Optional[List[float]] = None,
    order: Optional[int] = None,
    mesh_size_mm: Optional[float] = None,
    tolerance: float = 1e-6,
    solver: str = "auto",
) -> TorqueSweep:
    """Torque τ(θ) of the SPEC §4.2 motor by 3-D FEM (``fluxmap torque-sweep``), in memory.

    ``motor``: a motor file (``meshes/motor-cst*.toml``); the other arguments replace the
    file's ``[sweep]``/``[mesh]`` values as the CLI flags do: ``fields`` (T), ``angles``
    (``"start:stop:n"``, degrees), ``r_m_mm``/``l_m_mm`` (magnet radius/length grids, mm),
    ``order`` (1 or 2), ``mesh_size_mm``; ``tolerance`` is the relative Newton residual;
    ``solver``: ``"auto"`` or ``"per-angle"``.
    """
    run = _fluxmap.torque_sweep(
        motor, fields, angles, r_m_mm, l_m_mm, order, mesh_size_mm, tolerance, solver
    )
    r = run.rows()
    return TorqueSweep(
        field_t=r["field_T"],
        r_m_mm=r["r_m_mm"],
        l_m_mm=r["l_m_mm"],
        theta_deg=r["theta_deg"],
        tau_magnet_n_m=r["tau_magnet_Nm"],
        tau_cover_n_m=r["tau_cover_Nm"],
        tau_total_n_m=r["tau_total_Nm"],
        tau_total_mxb_n_m=r["tau_total_mxb_Nm"],
        geometries=run.geometries(),
        run=run,
    )


@dataclass(frozen=True, eq=False)
class Flight:
    """Time series of one scenario flight (:func:`fly`), n samples at the control instants,
    k thrusters; the layout of ``fluxmap simulate --out RUN.h5``.

    ``t`` (n,) s; ``eta``, ``eta_des``, ``error`` (n, 6) NED position (m, origin at the IP) and
    roll/pitch/yaw (rad); ``nu`` (n, 6) body velocities (m/s, rad/s); ``thrust`` (n, k) N and
    ``saturated`` (n, k) bool (at ±T_max); ``magnetic_wrench_body`` (n, 6) [F; τ] in body axes
    about the centre of volume (N, N·m); ``B_cv_fcc`` (n, 3) T, ``position_fcc`` and
    ``position_des_fcc`` (n, 3) m in the FCC frame; ``summary`` the run's figures of merit;
    ``warnings`` the route-clearance warnings.
    """

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    eta_des: np.ndarray
    error: np.ndarray
    thrust: np.ndarray
    saturated: np.ndarray
    magnetic_wrench_body: np.ndarray
    B_cv_fcc: np.ndarray
    position_fcc: np.ndarray
    position_des_fcc: np.ndarray
    thruster_names: List[str]
    control_period_s: float
    summary: Dict[str, Any]
    warnings: List[str]


def fly(scenario: Any, map: Any = None) -> Flight:
    """Fly a scenario once with the nominal vehicle (``fluxmap simulate``): ``scenario`` is a
    scenario file (``scenarios/*.toml``), ``map`` a field map overriding its
    ``disturbance.map``. The route is checked against the detector and the map before the run
    (errors raise :class:`FluxmapError`)."""
    return Flight(**_fluxmap.fly_scenario(scenario, map))
