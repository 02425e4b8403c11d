"""The package surface: the type stubs describe exactly the extension's public names, and
the pure-Python layer re-exports them."""
import ast
import pathlib

import fluxmap
from fluxmap import _fluxmap


def stub_names():
    tree = ast.parse((pathlib.Path(fluxmap.__file__).parent / "_fluxmap.pyi").read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_stubs_match_the_extension():
    public = {n for n in dir(_fluxmap) if not n.startswith("_")} | {"__version__"}
    aliases = {"PathLike", "Vec3", "Points", "F64", "Bool", "AxisSpec"}
    assert stub_names() == public
    assert not aliases & public


def test_package_exports():
    for name in fluxmap.__all__:
        assert hasattr(fluxmap, name), name
    assert fluxmap.MU0 == 4e-7 * 3.141592653589793
    assert fluxmap.loop is _fluxmap.loop
    assert fluxmap.__version__ == "0.1.0"
    # the extension's docstrings state units
    assert "A/m²" in fluxmap.solenoid.__doc__ and "T/m" in fluxmap.SourceModel.field_and_jacobian.__doc__
