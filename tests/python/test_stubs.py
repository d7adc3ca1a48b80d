"""The type stubs of the compiled engine (python/voxmocap/_core.pyi, written by
tools/gen_stubs.sh) name everything public that _core holds, so editors and type checkers
see the whole engine."""

import ast
import inspect
from pathlib import Path

import voxmocap
from voxmocap import _core

STUBS = Path(voxmocap.__file__).parent / "_core.pyi"


def _stub_names() -> dict[str, set[str]]:
    """Top-level names of the stubs, each with the names its class body defines."""
    tree = ast.parse(STUBS.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            members = set()
            for item in getattr(node, "body", []):
                if isinstance(item, (ast.FunctionDef, ast.ClassDef)):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets if isinstance(t, ast.Name))
            out[node.name] = members
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = set()
        elif isinstance(node, ast.Assign):
            out.update({t.id: set() for t in node.targets if isinstance(t, ast.Name)})
    return out


def test_stubs_and_marker_ship_with_the_package():
    assert STUBS.is_file(), "run tools/gen_stubs.sh"
    assert (STUBS.parent / "py.typed").is_file()


def test_every_public_name_of_the_engine_is_in_the_stubs():
    stubs = _stub_names()
    missing = []
    for name, value in vars(_core).items():
        if name.startswith("_"):
            continue
        if name not in stubs:
            missing.append(name)
        elif inspect.isclass(value):
            missing += [f"{name}.{m}" for m in vars(value) if not m.startswith("_") and m not in stubs[name]]
    assert not missing, f"not in _core.pyi (run tools/gen_stubs.sh): {missing}"
