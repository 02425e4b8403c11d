#!/usr/bin/env python3
"""Gmsh and meshio as peers of fluxmap's tetrahedral `.msh` 4.1 I/O (issue 4, mesh part).

Run from the repository root:  python3 validation/mesh3d_gmsh_meshio.py

1. Gmsh (Python API, OpenCASCADE) meshes a sphere of radius 0.1 m inside a ball of radius
   0.5 m with tetrahedra: physical volumes "sphere", "air", physical surfaces "outer",
   "sphere|air"; written as msh 4.1 ASCII. fluxmap's reader (`read_msh3d`, through the
   ignored test tests/mesh/mesh3d_peer.rs) must find the same node, tetrahedron and face counts
   and the same region volumes as computed here from Gmsh's own element data.
2. fluxmap's coaxial mesh of the SPEC §4.2 motor (coarse) is written with `write_msh3d`;
   meshio must read it with the same tetrahedron and face counts, physical groups and
   region volumes as fluxmap reports.

Creates validation/.venv-mesh3d (from validation/requirements-mesh3d.txt) on first use.
Stores the numbers in validation/results/mesh3d_peer.json. Exits non-zero on a mismatch.
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = ROOT / "validation" / ".venv-mesh3d"
OUT = ROOT / "validation" / "results"


def ensure_venv():
    """Re-exec inside validation/.venv-mesh3d, creating it when missing."""
    py = VENV / "bin" / "python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        return
    if not py.exists():
        subprocess.check_call([sys.executable, "-m", "venv", str(VENV)])
        req = ROOT / "validation" / "requirements-mesh3d.txt"
        subprocess.check_call([str(py), "-m", "pip", "install", "-q", "-r", str(req)])
    os.execv(str(py), [str(py)] + sys.argv)


def tet_volumes(points, tets):
    import numpy as np

    p = points[tets]
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    return np.abs(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6.0


def gmsh_sphere(path):
    """Mesh the sphere-in-ball model with Gmsh; return its reference numbers."""
    import gmsh
    import numpy as np

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("sphere")
    inner = gmsh.model.occ.addSphere(0, 0, 0, 0.1)
    outer = gmsh.model.occ.addSphere(0, 0, 0, 0.5)
    gmsh.model.occ.fragment([(3, outer)], [(3, inner)])
    gmsh.model.occ.synchronize()
    vols = gmsh.model.getEntities(3)
    # The smaller volume is the sphere.
    masses = {v[1]: gmsh.model.occ.getMass(3, v[1]) for v in vols}
    sphere_vol = min(masses, key=masses.get)
    air_vol = max(masses, key=masses.get)
    surfs = {s[1]: gmsh.model.occ.getMass(2, s[1]) for s in gmsh.model.getEntities(2)}
    sphere_surf = min(surfs, key=surfs.get)
    outer_surf = max(surfs, key=surfs.get)
    gmsh.model.addPhysicalGroup(3, [sphere_vol], 1, "sphere")
    gmsh.model.addPhysicalGroup(3, [air_vol], 2, "air")
    gmsh.model.addPhysicalGroup(2, [outer_surf], 3, "outer")
    gmsh.model.addPhysicalGroup(2, [sphere_surf], 4, "sphere|air")
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.08)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.02)
    gmsh.model.mesh.generate(3)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.write(str(path))
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = {int(t): i for i, t in enumerate(tags)}
    points = coords.reshape(-1, 3)
    ref = {"gmsh_version": gmsh.__version__, "region_volumes": {}, "faces": {}, "tets": 0}
    used = set()
    for name, ent in (("sphere", sphere_vol), ("air", air_vol)):
        _, _, nodes = gmsh.model.mesh.getElements(3, ent)
        tets = np.array([index[int(n)] for n in nodes[0]]).reshape(-1, 4)
        used.update(tets.ravel().tolist())
        ref["tets"] += len(tets)
        ref["region_volumes"][name] = float(tet_volumes(points, tets).sum())
    for name, ent in (("outer", outer_surf), ("sphere|air", sphere_surf)):
        _, el_tags, _ = gmsh.model.mesh.getElements(2, ent)
        ref["faces"][name] = len(el_tags[0])
    ref["nodes"] = len(used)
    gmsh.finalize()
    return ref


def meshio_motor(path):
    """Read fluxmap's motor mesh with meshio; counts and volumes per physical group."""
    import meshio
    import numpy as np

    m = meshio.read(path)
    # Physical tags are numbered per dimension: key by (tag, dim).
    names = {(int(v[0]), int(v[1])): k for k, v in m.field_data.items()}
    out = {"meshio_version": meshio.__version__, "region_volumes": {}, "faces": {}, "tets": 0}
    for block, phys in zip(m.cells, m.cell_data["gmsh:physical"]):
        if block.type == "tetra":
            vol = tet_volumes(m.points, block.data)
            out["tets"] += len(block.data)
            for tag in np.unique(phys):
                out["region_volumes"][names[(int(tag), 3)]] = float(vol[phys == tag].sum())
        elif block.type == "triangle":
            for tag in np.unique(phys):
                key = names[(int(tag), 2)]
                out["faces"][key] = out["faces"].get(key, 0) + int((phys == tag).sum())
    out["nodes"] = len(m.points)
    return out


def close(a, b, tol=1e-12):
    return abs(a - b) <= tol * max(abs(a), abs(b))


def main():
    ensure_venv()
    failures = []
    with tempfile.TemporaryDirectory() as d:
        work = pathlib.Path(d)
        gmsh_file = work / "gmsh_sphere.msh"
        ref = gmsh_sphere(gmsh_file)
        env = dict(os.environ, FLUXMAP_MESH3D_GMSH=str(gmsh_file), FLUXMAP_MESH3D_OUT=str(work))
        subprocess.check_call(
            ["cargo", "test", "--release", "--quiet", "--test", "mesh", "mesh3d_peer::", "--", "--ignored"],
            cwd=ROOT,
            env=env,
        )
        ours = json.loads((work / "fluxmap.json").read_text())
        peer = meshio_motor(str(work / "fluxmap_motor.msh"))
    read = ours["gmsh_read"]
    for key in ("nodes", "tets"):
        if read[key] != ref[key]:
            failures.append(f"gmsh sphere: fluxmap read {read[key]} {key}, gmsh has {ref[key]}")
    for name, vol in ref["region_volumes"].items():
        got = read["region_volumes"][read["region_names"].index(name)]
        if not close(got, vol):
            failures.append(f"gmsh sphere: region {name} volume {got} vs gmsh {vol}")
    for name, n in ref["faces"].items():
        got = read["faces_per_tag"][read["boundary_names"].index(name)]
        if got != n:
            failures.append(f"gmsh sphere: tag {name}: {got} faces vs gmsh {n}")
    if read["inverted"] != 0:
        failures.append("gmsh sphere: inverted tetrahedra after reading")
    motor = ours["motor"]
    if peer["tets"] != motor["tets"] or peer["nodes"] != motor["nodes"]:
        failures.append(f"motor: meshio {peer['tets']} tets / {peer['nodes']} nodes vs "
                        f"fluxmap {motor['tets']} / {motor['nodes']}")
    for name, vol in zip(motor["region_names"], motor["region_volumes"]):
        if not close(peer["region_volumes"].get(name, float("nan")), vol):
            failures.append(f"motor: region {name} volume meshio {peer['region_volumes'].get(name)} vs {vol}")
    for name, n in zip(motor["boundary_names"], motor["faces_per_tag"]):
        if n > 0 and peer["faces"].get(name) != n:
            failures.append(f"motor: tag {name}: meshio {peer['faces'].get(name)} faces vs {n}")
    result = {"gmsh_reference": ref, "fluxmap_read_of_gmsh": read, "meshio_read_of_fluxmap": peer,
              "fluxmap_motor": motor, "failures": failures}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "mesh3d_peer.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    if failures:
        sys.exit("\n".join(failures))
    print("mesh3d peer checks passed")


if __name__ == "__main__":
    main()
