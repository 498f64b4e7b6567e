"""The add-on's Blender side: the operator, its sidebar panel, menu entries and preferences.

``Repair Holes (srcurvann)`` (``mesh.srcurvann_repair``; Mesh > Clean Up in edit mode, Object >
Clean Up, and the sidebar's *srcurvann* tab) repairs the active mesh object's holes, all of them
or those touching the edit-mode selection. It sends the object's triangles (local coordinates)
to the ``srcurvann`` command, out of process (Blender's Python has no torch; the command's path
is a preference), shows the command's progress in the status bar (Esc cancels, leaving the mesh
as it was), and merges the result (:func:`engine.merge_plan`) in one undo step: the object keeps
its polygons wherever the repair kept their triangles, the original vertices never move, new
faces get the face attribute ``srcurvann_filled`` (1) and the material slot ``srcurvann_fill``,
new vertices the point attribute ``srcurvann_new``. Errors go to Blender's report; nothing is
written to the mesh before the whole result has been read and checked.
"""

import os
import shutil
import subprocess
import tempfile
import threading
import time

import bmesh
import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty, \
    StringProperty

from . import engine as eng

ADDON = __package__
FILL_MATERIAL = "srcurvann_fill"
FILL_ATTR = "srcurvann_filled"
NEW_ATTR = "srcurvann_new"
FILL_RGBA = (1.0, 0.0, 1.0, 1.0)        # the command's fill marker color, magenta
INPAINTERS = [
    ("curvunet", "Learned prior", "the shipped curvature prior (curvunet)"),
    ("none", "Coarse fill only", "Liepa's fill (CGAL), refined and faired, with no prior"),
    ("identity", "Identity", "the coarse fill through the deformation with its own curvature"),
    ("biharmonic", "Biharmonic", "a classical image inpainter (needs srcurvann[pipeline])"),
    ("telea", "Telea", "a classical image inpainter (needs srcurvann[pipeline])"),
]


def _options(owner):
    return {k: getattr(owner, k) for k in ("max_hole_edges", "max_hole_diameter", "keep_border",
                                           "inpainter", "strict", "selected_only")}


class SrcurvannPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    engine: StringProperty(
        name="srcurvann command", subtype="FILE_PATH", default="",
        description="The srcurvann executable (or its folder), e.g. a virtual environment's "
                    "bin/srcurvann; empty: the one on PATH")

    def draw(self, context):
        self.layout.prop(self, "engine")


class SrcurvannSettings(bpy.types.PropertyGroup):
    """The sidebar's options (the operator's, kept with the scene) and the last run's figures."""

    max_hole_edges: IntProperty(name="Max hole edges", default=0, min=0,
                                description="leave holes with more boundary edges open (0: none)")
    max_hole_diameter: FloatProperty(name="Max hole diameter", default=0.0, min=0.0,
                                     description="leave holes wider than this fraction of the "
                                                 "bounding-box diagonal open (0: none)")
    keep_border: BoolProperty(name="Keep border", default=False,
                              description="leave the longest boundary (an open scan's border) "
                                          "open")
    inpainter: EnumProperty(name="Inpainter", items=INPAINTERS, default="curvunet")
    strict: BoolProperty(name="Strict", default=False,
                         description="refuse a mesh with defects other than holes instead of "
                                     "removing what a manifold surface cannot keep")
    selected_only: BoolProperty(name="Selected holes only", default=False,
                                description="only the holes touching the edit-mode selection")
    last: StringProperty(name="Last repair", default="")


class Job:
    """One run of the engine: its files, process and stderr (read on a thread)."""

    def __init__(self, ob, options: dict, engine_path: str):
        me = ob.data
        if ob.mode == "EDIT":
            ob.update_from_editmode()
        if hasattr(me, "calc_loop_triangles"):
            me.calc_loop_triangles()
        n, t = len(me.vertices), len(me.loop_triangles)
        if t == 0:
            raise eng.EngineError(f"{ob.name}: the mesh has no faces")
        V = np.empty(n * 3, np.float32)
        me.vertices.foreach_get("co", V)
        T = np.empty(t * 3, np.int32)
        me.loop_triangles.foreach_get("vertices", T)
        P = np.empty(t, np.int32)
        me.loop_triangles.foreach_get("polygon_index", P)
        self.V, self.T, self.P = V.reshape(-1, 3).astype(np.float64), T.reshape(-1, 3), P
        self.name, self.options, self.t0 = ob.name, eng.Options(**options), time.perf_counter()
        props = {}
        if self.options.selected_only:
            sel = np.empty(n, bool)
            me.vertices.foreach_get("select", sel)
            if not sel.any():
                raise eng.EngineError(f"{ob.name}: nothing selected (Selected holes only)")
            props[eng.SELECTED] = sel
        exe = eng.find_engine(engine_path)
        self.dir = tempfile.mkdtemp(prefix="srcurvann-blender-")
        self.src, self.dst = os.path.join(self.dir, "in.ply"), os.path.join(self.dir, "out.ply")
        eng.write_ply(self.src, self.V, self.T, props)
        self.lines, self.state = [], None
        try:
            self.proc = subprocess.Popen(eng.command(exe, self.src, self.dst, self.options),
                                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                         text=True, env=eng.environment())
        except OSError as exc:
            self.cleanup()
            raise eng.EngineError(f"cannot run {exe}: {exc.strerror or exc}") from exc
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stderr:
            p = eng.progress(line)
            if p is not None:
                self.state = p
            else:
                self.lines.append(line.rstrip())

    def status(self) -> str:
        secs = time.perf_counter() - self.t0
        if self.state is None:
            return f"srcurvann: repairing {self.name} ({secs:.0f} s; Esc to cancel)"
        what, done, total = self.state
        return f"srcurvann: {what} {done}/{total} ({secs:.0f} s; Esc to cancel)"

    def fraction(self) -> float:
        return 0.0 if self.state is None or not self.state[2] else self.state[1] / self.state[2]

    def wait(self):
        self.proc.wait()
        self.reader.join()

    def cancel(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        self.reader.join(5)
        self.cleanup()

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def result(self):
        """The repair read back and its merge plan; raises EngineError for a failed run."""
        if self.proc.returncode != 0:
            raise eng.EngineError(f"srcurvann failed (exit {self.proc.returncode}): "
                                  f"{eng.last_error(chr(10).join(self.lines))}")
        V2, F2, vp, fp = eng.read_ply(self.dst)
        if "new" not in vp or "filled" not in fp:
            raise eng.EngineError("the engine wrote no new/filled marks: it is older than the "
                                  "add-on; update srcurvann")
        plan = eng.merge_plan(self.V, self.T, self.P, V2, F2, vp["new"] > 0, fp["filled"] > 0)
        summary = next((ln for ln in reversed(self.lines) if " -> " in ln), "")
        return plan, summary


def fill_slot(ob) -> int:
    """The index of the object's ``srcurvann_fill`` material slot, made if missing (an empty
    first slot is added to an object with none, so its faces keep their look)."""
    mat = bpy.data.materials.get(FILL_MATERIAL)
    if mat is None:
        mat = bpy.data.materials.new(FILL_MATERIAL)
        mat.diffuse_color = FILL_RGBA                # the viewport's solid shading
        mat.use_nodes = True                         # and the renderers'
        bsdf = mat.node_tree.nodes.get("Principled BSDF")
        if bsdf is not None:
            bsdf.inputs["Base Color"].default_value = FILL_RGBA
    me = ob.data
    for i, m in enumerate(me.materials):
        if m is not None and m.name == FILL_MATERIAL:
            return i
    if len(me.materials) == 0:
        me.materials.append(None)
    me.materials.append(mat)
    return len(me.materials) - 1


def apply_plan(ob, plan) -> dict:
    """Merge ``plan`` into the object's mesh (object mode) through one bmesh; returns counts."""
    me = ob.data
    slot = fill_slot(ob)
    bm = bmesh.new()
    try:
        bm.from_mesh(me)
        fl = bm.faces.layers.int.get(FILL_ATTR) or bm.faces.layers.int.new(FILL_ATTR)
        nl = bm.verts.layers.int.get(NEW_ATTR) or bm.verts.layers.int.new(NEW_ATTR)
        bm.verts.ensure_lookup_table()           # (after the layers: adding one reallocates)
        bm.faces.ensure_lookup_table()
        old = list(bm.verts)
        for i in plan.flip_polygons:
            bm.faces[int(i)].normal_flip()
        doomed = [bm.faces[int(i)] for i in plan.drop_polygons]
        if doomed:
            bmesh.ops.delete(bm, geom=doomed, context="FACES_ONLY")
        made = []
        for co in plan.new_coords:
            v = bm.verts.new(tuple(co))
            v[nl] = 1
            made.append(v)
        where = np.searchsorted(plan.new_ids, np.arange(len(plan.vmap)))

        def vert(i):
            j = plan.vmap[i]
            return old[j] if j >= 0 else made[where[i]]

        dup = 0
        for tri, is_fill in zip(plan.add_faces.tolist(), plan.add_filled.tolist()):
            try:
                f = bm.faces.new([vert(i) for i in tri])
            except ValueError:                   # the face exists already
                dup += 1
                continue
            if is_fill:
                f[fl] = 1
                f.material_index = slot
        bm.normal_update()
        bm.to_mesh(me)
    finally:
        bm.free()
    me.update()
    return {"new_vertices": len(plan.new_coords), "new_faces": int(plan.add_filled.sum()),
            "dropped": len(plan.drop_polygons), "flipped": len(plan.flip_polygons),
            "duplicates": dup}


class MESH_OT_srcurvann_repair(bpy.types.Operator):
    """Fill the active mesh's holes with srcurvann (curvature-image inpainting)"""

    bl_idname = "mesh.srcurvann_repair"
    bl_label = "Repair Holes (srcurvann)"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    max_hole_edges: IntProperty(name="Max hole edges", default=0, min=0,
                                description="leave holes with more boundary edges open (0: none)")
    max_hole_diameter: FloatProperty(name="Max hole diameter", default=0.0, min=0.0,
                                     description="leave holes wider than this fraction of the "
                                                 "bounding-box diagonal open (0: none)")
    keep_border: BoolProperty(name="Keep border", default=False)
    inpainter: EnumProperty(name="Inpainter", items=INPAINTERS, default="curvunet")
    strict: BoolProperty(name="Strict", default=False)
    selected_only: BoolProperty(name="Selected holes only", default=False)

    @classmethod
    def poll(cls, context):
        ob = context.active_object
        return ob is not None and ob.type == "MESH"

    def _engine_path(self, context) -> str:
        a = context.preferences.addons.get(ADDON)
        return a.preferences.engine if a is not None else ""

    def _start(self, context) -> bool:
        try:
            self._job = Job(context.active_object, _options(self), self._engine_path(context))
        except eng.EngineError as exc:
            self.report({"ERROR"}, str(exc))
            return False
        return True

    def execute(self, context):
        if not self._start(context):
            return {"CANCELLED"}
        self._job.wait()
        return self._finish(context)

    def invoke(self, context, event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        if not self._start(context):
            return {"CANCELLED"}
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.2, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        return {"RUNNING_MODAL"}

    def _stop_ui(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)

    def modal(self, context, event):
        if event.type == "ESC":
            self._stop_ui(context)
            self._job.cancel()
            self.report({"WARNING"}, "srcurvann: cancelled; the mesh is unchanged")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.workspace.status_text_set(self._job.status())
        context.window_manager.progress_update(int(100 * self._job.fraction()))
        if self._job.proc.poll() is None:
            return {"RUNNING_MODAL"}
        self._stop_ui(context)
        self._job.reader.join()
        return self._finish(context)

    def _finish(self, context):
        job = self._job
        ob = bpy.data.objects.get(job.name)
        try:
            if ob is None:
                raise eng.EngineError(f"{job.name}: the object is gone")
            plan, summary = job.result()
            edit = ob.mode == "EDIT"
            if edit:
                bpy.ops.object.mode_set(mode="OBJECT")
            try:
                counts = apply_plan(ob, plan)
            finally:
                if edit:
                    bpy.ops.object.mode_set(mode="EDIT")
        except (eng.EngineError, OSError, ValueError) as exc:
            self.report({"ERROR"}, f"srcurvann: {exc}")
            return {"CANCELLED"}
        except Exception as exc:                 # a bug: reported, the mesh left as it was
            self.report({"ERROR"}, f"srcurvann: internal error: {type(exc).__name__}: {exc} "
                                   f"(please report this line)")
            return {"CANCELLED"}
        finally:
            job.cleanup()
        secs = time.perf_counter() - job.t0
        line = (f"{counts['new_faces']} faces and {counts['new_vertices']} vertices added, "
                f"{counts['dropped']} polygons replaced, {secs:.1f} s")
        context.scene.srcurvann.last = f"{line} | {summary}" if summary else line
        self.report({"INFO"}, f"srcurvann: {line}")
        return {"FINISHED"}


class VIEW3D_PT_srcurvann(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "srcurvann"
    bl_label = "Hole repair"

    def draw(self, context):
        s = context.scene.srcurvann
        col = self.layout.column()
        for k in ("inpainter", "max_hole_edges", "max_hole_diameter", "keep_border", "strict",
                  "selected_only"):
            col.prop(s, k)
        op = col.operator(MESH_OT_srcurvann_repair.bl_idname, icon="MOD_REMESH")
        for k, v in _options(s).items():
            setattr(op, k, v)
        if s.last:
            box = self.layout.box()
            for part in s.last.split(" | "):
                box.label(text=part)


def _menu(self, context):
    self.layout.operator(MESH_OT_srcurvann_repair.bl_idname)


MENUS = ("VIEW3D_MT_edit_mesh_clean", "VIEW3D_MT_object_cleanup")
CLASSES = (SrcurvannPreferences, SrcurvannSettings, MESH_OT_srcurvann_repair, VIEW3D_PT_srcurvann)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.srcurvann = PointerProperty(type=SrcurvannSettings)
    for m in MENUS:
        menu = getattr(bpy.types, m, None)
        if menu is not None:
            menu.append(_menu)


def unregister():
    for m in MENUS:
        menu = getattr(bpy.types, m, None)
        if menu is not None:
            menu.remove(_menu)
    del bpy.types.Scene.srcurvann
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
