"""The Python example reproduces the numbers the README states for it."""
import subprocess
import sys


def test_example_prints_the_readme_numbers(root):
    out = subprocess.run(
        [sys.executable, str(root / "examples/python/field_of_fcc_hh.py")],
        check=True, capture_output=True, text=True,
    ).stdout.splitlines()
    readme = " ".join((root / "README.md").read_text().split())
    assert out == [
        "B_z at the IP: 4.082052 T",
        "|B| at (0, 8, 12) m: 4.6995e-01 T, |grad B| 1.4843e-01 T/m",
        "main solenoid alone at its centre: 4.000000 T",
    ]
    for line in out:
        assert f"`{line}`" in readme, line
