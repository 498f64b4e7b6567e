"""dvc.yaml deps cannot drift: every library module a stage can import, walked transitively from
its entry in pipeline.py, is covered by that stage's deps (a file or a folder above it), or an
edit there would leave outputs stale while `dvc status` says all is current."""
import ast
from pathlib import Path

import pytest
import yaml

from conftest import REPO

SRC = REPO / "src"
PKG = "srcurvann"


def module_file(name: str) -> Path | None:
    base = SRC.joinpath(*name.split("."))
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def imports_of(tree, module: str) -> set:
    """Every srcurvann module named by an import anywhere in ``tree`` (function bodies too),
    with each parent package (importing a.b.c runs a/__init__ and a/b/__init__)."""
    out = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:                           # relative import
                parts = module.split(".")[: -node.level]
                base = ".".join(parts + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        for n in names:
            if n == PKG or n.startswith(PKG + "."):
                parts = n.split(".")
                for i in range(1, len(parts) + 1):
                    if module_file(".".join(parts[:i])):
                        out.add(".".join(parts[:i]))
    return out


def closure(start: set) -> set:
    seen, todo = set(), list(start)
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        f = module_file(m)
        todo += imports_of(ast.parse(f.read_text()), m) - seen
    return seen


def stage_entry_imports(stage: str) -> set:
    """The modules the stage's function ``_STAGE`` in pipeline.py imports, with those of every
    pipeline.py function it calls (transitively), plus pipeline's own."""
    tree = ast.parse((SRC / PKG / "pipeline.py").read_text())
    defs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    seen, todo = set(), [f"_{stage}"]
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        todo += [c.func.id for c in ast.walk(defs[name]) if isinstance(c, ast.Call)
                 and isinstance(c.func, ast.Name) and c.func.id in defs]
    top = ast.Module(body=[n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))],
                     type_ignores=[])
    out = imports_of(top, f"{PKG}.pipeline")
    for name in seen:
        out |= imports_of(defs[name], f"{PKG}.pipeline")
    return out


PIPELINES = ("dvc.yaml", "prior/dvc.yaml", "prior/crossval/dvc.yaml")   # the main pipeline, the prior's recipe, its CV


def dvc_stages():
    for file in PIPELINES:
        stages = yaml.safe_load((REPO / file).read_text())["stages"]
        prefix = "" if file == "dvc.yaml" else f"{Path(file).parent}:"
        for name, st in stages.items():
            body = st.get("do", st)
            entry = body["cmd"].split("stages.")[1].split()[0]           # python -m stages.NAME
            yield prefix + name, entry, [d if isinstance(d, str) else next(iter(d))
                                         for d in body["deps"]]


def uncovered(stage: str, deps) -> list:
    need = closure(stage_entry_imports(stage)) | {f"{PKG}.pipeline"}
    files = sorted(module_file(m).relative_to(REPO).as_posix() for m in need)
    return [f for f in files if not any(f == d or f.startswith(d.rstrip("/") + "/") for d in deps)]


@pytest.mark.parametrize("name, entry, deps", list(dvc_stages()), ids=lambda x: str(x)[:20])
def test_stage_deps_cover_every_library_module_it_imports(name, entry, deps):
    missing = uncovered(entry, deps)
    assert not missing, f"dvc.yaml stage '{name}' misses deps {missing}"


def test_the_walk_finds_what_a_stage_imports():
    """The check has teeth: the repair stage reaches the fill, the inpainters and the nets."""
    need = closure(stage_entry_imports("repair"))
    assert {"srcurvann.roi.fill", "srcurvann.inpaint.learned", "srcurvann.inpaint.nets.lama",
            "srcurvann.mesh.io"} <= need
    assert uncovered("repair", ["src/srcurvann/repair"])           # a short list is caught


# The library's layers, bottom to top (declared here once; srcurvann/__init__.py describes them).
# A module may import its own layer and the layers below, never one above.
LAYERS = (
    ("core",),
    ("mesh", "viz"),
    ("images",),
    ("data",),
    ("inpaint",),
    ("roi",),
    ("dataset",),
    ("evaluate",),
    ("repair",),
    ("prior",),
    ("api", "report"),
    ("pipeline",),
    ("cli",),
    ("blender",),          # the Blender add-on: it imports no other srcurvann module
)


def layer_of(module: str) -> int:
    part = module.split(".")[1] if "." in module else ""
    for i, names in enumerate(LAYERS):
        if part in names:
            return i
    return -1                       # the package's __init__: it imports nothing of its own


def import_graph() -> dict:
    """module -> the srcurvann modules it imports (function bodies too), parents excluded."""
    mods = {}
    for f in sorted((SRC / PKG).rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = f
    graph = {}
    for m, f in mods.items():
        graph[m] = {n for n in imports_of(ast.parse(f.read_text()), m)
                    if n != m and not m.startswith(n + ".") and n != PKG}
    return graph


def cycles(graph: dict) -> list:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_every_module_has_a_layer():
    missing = sorted(m for m in import_graph() if m != PKG and layer_of(m) < 0)
    assert not missing, f"add these to LAYERS: {missing}"


def test_no_import_circle():
    found = cycles(import_graph())
    assert not found, f"import circles: {found}"


def test_no_import_up_the_layers():
    up = [f"{m} -> {n}" for m, deps in import_graph().items() for n in sorted(deps)
          if layer_of(n) > layer_of(m)]
    assert not up, f"imports up the layers: {up}"


def test_the_layer_checks_have_teeth():
    """A circle and an upward import made up here are caught."""
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert layer_of("srcurvann.roi.fill") < layer_of("srcurvann.repair.core")
    assert layer_of("srcurvann.mesh.io") < layer_of("srcurvann.dataset.roi_pairs")
