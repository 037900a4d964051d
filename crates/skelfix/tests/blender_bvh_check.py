"""A BVH written by skelfix imported by Blender's own BVH importer, its bones' heads compared
with the joints skelfix reads from the same file. Not run by CI (Blender is a large install);
run by hand after changing the BVH writer:

    apt-get install -y --no-install-recommends blender
    skelfix refine REC -o /tmp/x.bvh --times working && skelfix convert /tmp/x.bvh -o /tmp/x.csv
    blender -b --factory-startup --python crates/skelfix/tests/blender_bvh_check.py -- /tmp/x.bvh /tmp/x.csv

Prints the joint-frames compared and the largest and median distance (metres). Imported with
the file's axes kept (forward Y, up Z: no axis change) and centimetres scaled to metres.
"""
import builtins
import csv
import math
import statistics
import sys

import bpy

# Blender 3.4's importer opens files with mode "rU", which Python 3.11 refuses.
_open = builtins.open
builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)

bvh_path, csv_path = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=0.01, axis_forward="Y", axis_up="Z",
                        rotate_mode="NATIVE", update_scene_fps=True, update_scene_duration=True)
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
with open(csv_path) as f:
    rows = list(csv.reader(l for l in f if not l.startswith("#")))
head = rows[0]
first, last = (int(x) for x in arm.animation_data.action.frame_range)
d = []
for i, frame in enumerate(range(first, last + 1)):
    bpy.context.scene.frame_set(frame)
    row = rows[1 + i]
    for b in arm.pose.bones:
        if b.name + "_x" in head:
            k = head.index(b.name + "_x")
            p = arm.matrix_world @ b.head
            d.append(math.dist(p, [float(row[k + a]) for a in range(3)]))
print(f"blender: {len(d)} joint-frames, max {max(d):.3g} m, median {statistics.median(d):.3g} m")
