"""Runs inside Blender: imports BVH files with Blender's own importer (io_anim_bvh) and writes
what Blender made of them, for tests/tools/import_check.py.

  blender -b --factory-startup --python tests/tools/blender/bvh_dump.py -- OUT.json \
      FILE.bvh FK.json [FILE.bvh FK.json ...]

Each FK.json is fk_dump's output for the file before it; its sampled frames are the ones
written. OUT.json gets a list with, per file, {"bones": [bone names, creation (= file) order], "frames": N, "fps": scene fps,
"samples": [{"frame": F, "joints": [[x,y,z] bone head in world space, per bone]}]}. The import
keeps the file's axes (axis_forward="Y", axis_up="Z" is the identity conversion), scale 1,
native Euler orders, and BVH frame F at Blender frame F + 1 (frame_start=1).
"""
import builtins
import json
import sys

import bpy
import io_anim_bvh.import_bvh as import_bvh

# Debian bookworm's Blender 3.4.1 runs Python 3.11, where open(path, "rU") is an error; the
# packaged importer still opens files that way. Give that module an open() without "U".
import_bvh.open = lambda f, mode="r", *a, **k: builtins.open(f, mode.replace("U", ""), *a, **k)


def dump(bvh_path, fk_path):
    with open(fk_path) as f:
        fk = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = bpy.ops.import_anim.bvh(filepath=bvh_path, axis_forward="Y", axis_up="Z",
                                     global_scale=1.0, rotate_mode="NATIVE", frame_start=1,
                                     use_fps_scale=False, update_scene_fps=True,
                                     update_scene_duration=True, use_cyclic=False)
    if result != {"FINISHED"}:
        raise SystemExit("import of %s failed: %s" % (bvh_path, result))
    arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
    scene = bpy.context.scene
    first, last = arm.animation_data.action.frame_range
    samples = []
    for s in fk["samples"]:
        scene.frame_set(s["frame"] + 1)
        samples.append({"frame": s["frame"],
                        "joints": [list(arm.matrix_world @ pb.head) for pb in arm.pose.bones]})
    return {"bones": [b.name for b in arm.data.bones], "frames": int(round(last - first)) + 1,
            "fps": scene.render.fps / scene.render.fps_base, "samples": samples}


args = sys.argv[sys.argv.index("--") + 1:]
out = [dump(bvh, fk) for bvh, fk in zip(args[1::2], args[2::2])]
with open(args[0], "w") as f:
    json.dump(out, f)
