#!/usr/bin/env python3
"""Generate fields/fcc-hh-forward-dipoles.toml: the FCC-hh main solenoid plus two forward
racetrack dipoles (the alternative magnet layout of the FCC-hh CDR, SPEC §2.1).

Chosen dimensions (the CDR gives only the ~4 T·m field integral, not the coil geometry):
- each forward dipole is a pair of flat racetrack coils in the planes y = ±GAP/2, with
  straight legs along z at x = ±END_R and semicircular ends of radius END_R;
- straight-leg length STRAIGHT, centred at z = ±Z_C (where the forward solenoids sit in the
  baseline layout); the coil envelope then spans z = Z_C ± (STRAIGHT/2 + END_R);
- both coils of a pair circulate the same way (field along +y between them at z > 0);
  the dipole at z < 0 has the opposite polarity, so the beam's net deflection cancels;
- the ampere-turns are set so that ∫B_y dz along the beam axis over z > 0 (the part of the
  axis nearer this dipole, z from 0 to +infinity) is 4.0 T·m, evaluated here with a plain
  numerical Biot–Savart sum; `fluxmap`'s tests re-check it with the exact segment kernel.

Run: python3 fields/gen_forward_dipoles.py > fields/fcc-hh-forward-dipoles.toml
"""
import math

GAP = 3.0        # m, distance between the two coil planes of a pair (free vertical aperture)
END_R = 1.0      # m, radius of the racetrack ends (half the coil width)
STRAIGHT = 3.0   # m, straight-leg length along z
Z_C = 14.0       # m, centre of each forward dipole
N_ARC = 24       # segments per semicircular end
TARGET = 4.0     # T·m
MU0 = 4e-7 * math.pi


def racetrack(y, zc):
    """Vertices of one racetrack in the plane y, counter-clockwise seen from +y."""
    h = STRAIGHT / 2
    pts = []
    for centre, t0 in ((zc + h, 0.0), (zc - h, math.pi)):
        for i in range(N_ARC + 1):
            t = t0 + math.pi * i / N_ARC
            pts.append((END_R * math.cos(t), y, centre + END_R * math.sin(t)))
    if signed_area_about_y(pts) < 0:
        pts.reverse()
    return pts


def segment_b(a, b, p, current):
    """B of a straight segment a→b at point p (exact Biot–Savart)."""
    ax, ay, az = (p[0] - a[0], p[1] - a[1], p[2] - a[2])
    bx, by, bz = (p[0] - b[0], p[1] - b[1], p[2] - b[2])
    na = math.sqrt(ax * ax + ay * ay + az * az)
    nb = math.sqrt(bx * bx + by * by + bz * bz)
    cx, cy, cz = (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)
    den = na * nb * (na * nb + ax * bx + ay * by + az * bz)
    f = MU0 * current / (4 * math.pi) * (na + nb) / den
    return (f * cx, f * cy, f * cz)


def by_on_axis(coils, z):
    s = 0.0
    for pts, cur in coils:
        for i in range(len(pts)):
            s += segment_b(pts[i], pts[(i + 1) % len(pts)], (0.0, 0.0, z), cur)[1]
    return s


def signed_area_about_y(pts):
    # area vector y-component: 1/2 sum (z_i x_{i+1} - x_i z_{i+1})
    return 0.5 * sum(pts[i][2] * pts[(i + 1) % len(pts)][0] - pts[i][0] * pts[(i + 1) % len(pts)][2] for i in range(len(pts)))


def main():
    up, down = racetrack(GAP / 2, Z_C), racetrack(-GAP / 2, Z_C)
    coils = [(up, 1.0), (down, 1.0)]
    # Integrate By over z in [0, 400] m with the trapezoid rule on a fine graded mesh.
    zs = [0.0]
    while zs[-1] < 400.0:
        zs.append(zs[-1] + (0.01 if zs[-1] < 30 else 0.5))
    vals = [by_on_axis(coils, z) for z in zs]
    integral = sum(0.5 * (vals[i] + vals[i + 1]) * (zs[i + 1] - zs[i]) for i in range(len(zs) - 1))
    current = TARGET / integral
    for line in __doc__.split("Run:")[0].strip().splitlines():
        print(("# " + line).rstrip())
    print(f"# Ampere-turns per racetrack: {current:.6e} A (integral per ampere {integral:.6e} T·m/A).\n")
    baseline = open(__file__.replace("gen_forward_dipoles.py", "fcc-hh.toml")).read()
    main_coil = baseline.split("[[solenoid]]")[1]
    print("# Main solenoid: as in fields/fcc-hh.toml (FCC-hh reference geometry v7).")
    print("[[solenoid]]" + main_coil.rstrip())
    for zc, sign, label in ((Z_C, 1.0, "positive_z"), (-Z_C, -1.0, "negative_z")):
        for y, side in ((GAP / 2, "top"), (-GAP / 2, "bottom")):
            pts = racetrack(y, zc)
            print("\n[[polyline]]")
            print(f'name = "forward_dipole_{label}_{side}"')
            print(f"current = {sign * current:.9e}  # A (ampere-turns of the winding)")
            print("closed = true")
            print("points = [")
            for p in pts:
                print(f"  [{p[0]:.9f}, {p[1]:.9f}, {p[2]:.9f}],")
            print("]")


if __name__ == "__main__":
    main()
