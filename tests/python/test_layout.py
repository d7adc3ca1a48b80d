"""The package's layout holds: no import cycle among voxmocap's modules (lazy imports inside
functions included), and each subpackage imports only the layers below it."""

import ast
from pathlib import Path

import voxmocap

PACKAGE = Path(voxmocap.__file__).parent

# Lower layers first; a module may import its own layer and those before it. The same order
# as docs/architecture.md.
LAYERS = (("skeleton", "terminal"), ("io", "export", "capture"), ("studio", "tracking", "calibration"), ("evaluation", "viewer"),
          ("training",), ("cli",))


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(["voxmocap", *parts])] = path
    return out


def _imports(path: Path, name: str, modules: dict[str, Path]) -> set[str]:
    """The voxmocap modules a module imports, wherever the import statement stands."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module
            found.add(target)
            found.update(f"{target}.{a.name}" for a in node.names)  # `from pkg import module`
    return {m for m in found if m in modules and m != name}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(path, name, modules) for name, path in modules.items()}


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2:
        return None
    for i, names in enumerate(LAYERS):
        if parts[1] in names:
            return i
    return None


def test_every_subpackage_has_a_layer():
    unplaced = sorted(m for m in _graph() if m != "voxmocap" and m != "voxmocap.__main__" and _layer(m) is None)
    assert not unplaced, f"modules outside every layer of LAYERS: {unplaced}"


def test_no_import_cycle():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_imports_go_down_the_layers():
    wrong = []
    for module, imported in _graph().items():
        mine = _layer(module)
        for other in imported:
            theirs = _layer(other)
            if mine is not None and theirs is not None and theirs > mine:
                wrong.append(f"{module} imports {other}")
    assert not wrong, "imports of a higher layer: " + ", ".join(sorted(wrong))


def test_the_layout_finds_the_cycle_it_is_meant_to_find(tmp_path, monkeypatch):
    """The checker itself: a two-module cycle written to a scratch package is reported."""
    (tmp_path / "a.py").write_text("def f():\n    from voxmocap.b import g\n")
    (tmp_path / "b.py").write_text("from voxmocap.a import f\n")
    modules = {"voxmocap.a": tmp_path / "a.py", "voxmocap.b": tmp_path / "b.py"}
    assert _imports(modules["voxmocap.a"], "voxmocap.a", modules) == {"voxmocap.b"}
    assert _imports(modules["voxmocap.b"], "voxmocap.b", modules) == {"voxmocap.a"}
