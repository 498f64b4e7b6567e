"""A picture of the Blender add-on's result, rendered by Blender itself (``bpy``).

    .venv-blender/bin/python benchmarks/blender_look.py MESH.ply OUT_DIR [--engine PATH]

Installs the add-on's zip into a fresh Blender session, imports ``MESH.ply``, runs
``mesh.srcurvann_repair`` on it as a click would (one undo step) and renders the object before
and after (Cycles on the CPU, a few samples) to ``OUT_DIR/before.png`` and ``after.png``, the
fill in its ``srcurvann_fill`` material. Prints the operator's report line and the seconds.
"""
from __future__ import annotations

import argparse
import importlib.util

import os
import shutil
import tempfile
import time
from pathlib import Path

import bpy
from mathutils import Vector

REPO = Path(__file__).resolve().parents[1]


def install_addon(tmp: Path) -> None:
    spec = importlib.util.spec_from_file_location("addon_build",
                                                  REPO / "src/srcurvann/blender/build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    z = mod.build(tmp / "srcurvann_blender.zip")
    bpy.ops.extensions.package_install_files(filepath=str(z), repo="user_default",
                                             enable_on_install=True)


def stage(ob, direction) -> None:
    """A camera and a sun looking at ``ob`` from ``direction`` (object's bounding box)."""
    pts = [ob.matrix_world @ Vector(c) for c in ob.bound_box]
    center = sum(pts, Vector()) / 8
    size = max((p - center).length for p in pts)
    d = Vector(direction).normalized()
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    bpy.context.scene.collection.objects.link(cam)
    cam.location = center + d * size * 3.2
    cam.rotation_euler = (center - cam.location).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = 50
    bpy.context.scene.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = cam.rotation_euler
    sun.data.energy = 3.0
    world = bpy.data.worlds.new("w")
    world.color = (0.8, 0.8, 0.8)
    bpy.context.scene.world = world


def render(path: Path) -> None:
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = 16
    sc.render.resolution_x = sc.render.resolution_y = 480
    sc.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mesh", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--engine", default=os.environ.get("SRCURVANN_ENGINE")
                    or str(REPO / ".venv" / "bin" / "srcurvann"))
    ap.add_argument("--direction", type=float, nargs=3, default=(1.0, -1.0, 0.6))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    tmp = Path(tempfile.mkdtemp(prefix="srcurvann-look-"))
    try:
        install_addon(tmp)
        bpy.context.preferences.addons["bl_ext.user_default.srcurvann"].preferences.engine = \
            args.engine
        bpy.ops.wm.ply_import(filepath=str(args.mesh))
        ob = bpy.context.active_object
        grey = bpy.data.materials.new("scan")
        grey.use_nodes = True
        grey.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = \
            (0.7, 0.7, 0.7, 1)
        ob.data.materials.append(grey)
        stage(ob, args.direction)
        render(args.out / "before.png")
        t0 = time.perf_counter()
        r = bpy.ops.mesh.srcurvann_repair("EXEC_DEFAULT", True)
        print(f"operator: {r}, {time.perf_counter() - t0:.1f} s; "
              f"{bpy.context.scene.srcurvann.last}")
        render(args.out / "after.png")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print(f"wrote {args.out / 'before.png'} and {args.out / 'after.png'}")


if __name__ == "__main__":
    main()

