"""Field of the FCC-hh detector magnet from Python (the README's "Python" section).

Run from anywhere after `pip install ./python`:  python examples/python/field_of_fcc_hh.py

Loads the shipped baseline `fields/fcc-hh.toml` (three coaxial solenoids, each 4 T alone at
its own centre), evaluates B and its Jacobian at the interaction point and at a point of the
cavern (FCC frame: z along the beam, y up; m, T, T/m), and checks one coil alone against the
4 T it was sized for. Run by python/tests/test_example.py, which compares the printed lines
with the README.
"""
import pathlib

import numpy as np

import fluxmap

ROOT = pathlib.Path(__file__).resolve().parents[2]

model = fluxmap.load_sources(ROOT / "fields" / "fcc-hh.toml")
points = np.array([[0.0, 0.0, 0.0], [0.0, 8.0, 12.0]])
b, j = model.field_and_jacobian(points)  # (2, 3) T and (2, 3, 3) T/m, J[k, i, j] = dB_i/dx_j
print(f"B_z at the IP: {b[0, 2]:.6f} T")
print(f"|B| at (0, 8, 12) m: {np.linalg.norm(b[1]):.4e} T, |grad B| {np.linalg.norm(j[1]):.4e} T/m")
main = fluxmap.solenoid([0, 0, 0], [0, 0, 1], 5.45, 6.00, 19.0, current_density=6.757259e6)
print(f"main solenoid alone at its centre: {main.field(np.zeros(3))[2]:.6f} T")
