"""The Blender add-on in real Blender (``bpy``, Blender as a Python module): ``make test-blender``.

Skipped where ``bpy`` is absent (the main test environment). ``make test-blender`` makes
``.venv-blender`` with ``bpy`` and runs this file there, without the suite's conftest (that
environment has no srcurvann), with ``SRCURVANN_ENGINE`` naming the main environment's
``srcurvann`` command, which the add-on drives out of process.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
import bmesh  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
ENGINE = os.environ.get("SRCURVANN_ENGINE") or shutil.which("srcurvann") or \
    str(REPO / ".venv" / "bin" / "srcurvann")
MODULE = "bl_ext.user_default.srcurvann"


def _build(tmp):
    spec = importlib.util.spec_from_file_location("addon_build",
                                                  REPO / "src/srcurvann/blender/build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build(Path(tmp) / "srcurvann_blender.zip")


@pytest.fixture(scope="module")
def addon(tmp_path_factory):
    if not os.access(ENGINE, os.X_OK):
        pytest.skip(f"no srcurvann command at {ENGINE} (set SRCURVANN_ENGINE)")
    zip_path = _build(tmp_path_factory.mktemp("addon"))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    r = bpy.ops.extensions.package_install_files(filepath=str(zip_path), repo="user_default",
                                                 enable_on_install=True)
    assert r == {"FINISHED"}
    yield bpy.context.preferences.addons[MODULE]


def _engine(addon, path=ENGINE):
    bpy.context.preferences.addons[MODULE].preferences.engine = path


def holed_sphere(name="scan", holes=((0.0, 0.0, 1.0),), radius=0.35):
    """A UV sphere (quads, triangles at the poles) with the faces near each point removed;
    returns the object and its boundary edge count per hole."""
    bpy.ops.object.select_all(action="DESELECT") if bpy.context.object else None
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=1.0)
    ob = bpy.context.active_object
    ob.name = name
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    gone = [f for f in bm.faces
            if min(np.linalg.norm(np.array(f.calc_center_median()) - np.array(c)) for c in holes)
            < radius]
    bmesh.ops.delete(bm, geom=gone, context="FACES_ONLY")
    bmesh.ops.delete(bm, geom=[v for v in bm.verts if not v.link_faces], context="VERTS")
    bm.to_mesh(ob.data)
    bm.free()
    ob.data.update()
    return ob


def arrays(ob):
    me = ob.data
    V = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", V)
    return V.reshape(-1, 3), [tuple(p.vertices) for p in me.polygons]


def boundary_edges(ob) -> int:
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    n = sum(1 for e in bm.edges if e.is_boundary)
    bm.free()
    return n


def test_register_and_unregister(addon):
    assert hasattr(bpy.types, "MESH_OT_srcurvann_repair")
    assert hasattr(bpy.types.Scene, "srcurvann")
    import addon_utils

    addon_utils.disable(MODULE, default_set=True)
    assert not hasattr(bpy.types, "MESH_OT_srcurvann_repair")
    assert not hasattr(bpy.types.Scene, "srcurvann")
    addon_utils.enable(MODULE, default_set=True)
    assert hasattr(bpy.types, "MESH_OT_srcurvann_repair")


def test_operator_closes_the_hole_and_keeps_the_originals(addon):
    _engine(addon)
    ob = holed_sphere()
    V0, P0 = arrays(ob)
    assert boundary_edges(ob) > 0
    r = bpy.ops.mesh.srcurvann_repair(inpainter="curvunet")
    assert r == {"FINISHED"}
    V1, P1 = arrays(ob)
    assert boundary_edges(ob) == 0                         # closed
    assert np.array_equal(V1[: len(V0)], V0)               # the originals, bit for bit
    assert len(V1) > len(V0)
    assert P1[: len(P0)] == P0                             # the quads and triangles kept
    filled = np.zeros(len(ob.data.polygons), np.int32)
    ob.data.attributes["srcurvann_filled"].data.foreach_get("value", filled)
    assert filled[: len(P0)].sum() == 0 and filled[len(P0):].all()
    slots = [m.name if m else None for m in ob.data.materials]
    assert "srcurvann_fill" in slots
    mi = np.zeros(len(ob.data.polygons), np.int32)
    ob.data.polygons.foreach_get("material_index", mi)
    assert (mi[len(P0):] == slots.index("srcurvann_fill")).all() and (mi[: len(P0)] == 0).all()
    assert "srcurvann:" in bpy.context.scene.srcurvann.last or bpy.context.scene.srcurvann.last


def test_undo_restores_the_input(addon):
    _engine(addon)
    ob = holed_sphere()
    V0, P0 = arrays(ob)
    bpy.ops.ed.undo_push(message="before the repair")
    # as a click in the UI calls it: with an undo push (a script's call has none by default)
    assert bpy.ops.mesh.srcurvann_repair("EXEC_DEFAULT", True, inpainter="none") == {"FINISHED"}
    assert boundary_edges(bpy.data.objects["scan"]) == 0
    bpy.ops.ed.undo()
    ob = bpy.data.objects["scan"]
    V1, P1 = arrays(ob)
    assert np.array_equal(V1, V0) and P1 == P0
    assert boundary_edges(ob) > 0


def test_selection_repairs_only_its_holes(addon):
    _engine(addon)
    ob = holed_sphere(holes=((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)))
    before = boundary_edges(ob)
    bpy.context.view_layer.objects.active = ob
    bpy.ops.object.mode_set(mode="EDIT")
    bm = bmesh.from_edit_mesh(ob.data)
    for v in bm.verts:
        v.select_set(v.co.z > 0.5)                         # around the top hole only
    bm.select_flush(True)
    bmesh.update_edit_mesh(ob.data)
    r = bpy.ops.mesh.srcurvann_repair(inpainter="none", selected_only=True)
    assert r == {"FINISHED"}
    assert ob.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    bm = bmesh.new()
    bm.from_mesh(ob.data)
    open_z = [(e.verts[0].co.z + e.verts[1].co.z) / 2 for e in bm.edges if e.is_boundary]
    bm.free()
    assert 0 < len(open_z) < before                        # the bottom hole stays open
    assert max(open_z) < -0.5                              # and only it


def test_a_wrong_engine_path_is_reported(addon, tmp_path):
    _engine(addon, str(tmp_path / "no-such-srcurvann"))
    ob = holed_sphere()
    V0, P0 = arrays(ob)
    # the operator reports an error and cancels; Blender hands a script's caller the report as a
    # RuntimeError (in the UI it is the report bar's message)
    with pytest.raises(RuntimeError, match=r"^Error: srcurvann engine not found at .*preferences"):
        bpy.ops.mesh.srcurvann_repair(inpainter="none")
    V1, P1 = arrays(ob)
    assert np.array_equal(V1, V0) and P1 == P0              # nothing half-written
    _engine(addon)


def test_an_engine_failure_is_reported_and_changes_nothing(addon, tmp_path):
    bad = tmp_path / "srcurvann"
    bad.write_text("#!/bin/sh\necho 'repair: in.ply: something went wrong' >&2\nexit 2\n")
    bad.chmod(0o755)
    _engine(addon, str(bad))
    ob = holed_sphere()
    V0, P0 = arrays(ob)
    with pytest.raises(RuntimeError, match=r"^Error: srcurvann: srcurvann failed \(exit 2\): "
                                           r"repair: in.ply: something went wrong"):
        bpy.ops.mesh.srcurvann_repair(inpainter="none")
    V1, P1 = arrays(ob)
    assert np.array_equal(V1, V0) and P1 == P0
    _engine(addon)


def _ui():
    import importlib

    return importlib.import_module(MODULE + ".ui")


def test_progress_reaches_the_status_line(addon):
    """What the modal operator shows in the status bar each tick (the event loop itself needs a
    window, which bpy in the background has not)."""
    ui = _ui()
    ob = holed_sphere(holes=((0.0, 0.0, 1.0), (0.0, 0.0, -1.0)))
    job = ui.Job(ob, dict(max_hole_edges=0, max_hole_diameter=0.0, keep_border=False,
                          inpainter="identity", strict=False, selected_only=False), ENGINE)
    assert job.status().startswith("srcurvann: repairing scan")
    job.wait()
    assert job.state == ("holes", 2, 2) and job.fraction() == 1.0
    assert job.status().startswith("srcurvann: holes 2/2") and "Esc to cancel" in job.status()
    plan, summary = job.result()
    assert "2 holes" in summary and len(plan.new_coords) > 0
    job.cleanup()
    assert not os.path.exists(job.dir)


def test_cancel_stops_the_engine_and_leaves_nothing(addon):
    ui = _ui()
    ob = holed_sphere()
    V0, P0 = arrays(ob)
    job = ui.Job(ob, dict(max_hole_edges=0, max_hole_diameter=0.0, keep_border=False,
                          inpainter="curvunet", strict=False, selected_only=False), ENGINE)
    job.cancel()                                           # as Esc does
    assert job.proc.poll() is not None and not os.path.exists(job.dir)
    V1, P1 = arrays(ob)
    assert np.array_equal(V1, V0) and P1 == P0
