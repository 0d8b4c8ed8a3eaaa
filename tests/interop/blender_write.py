# Run by Blender: blender -b --factory-startup --python-exit-code 1 --python blender_write.py
#   -- OUTDIR
# Makes a small animated grid (a Wave modifier), then writes what Blender itself exports:
#   OUTDIR/seq.obj  via bpy.ops.wm.obj_export(export_animation=True) -> seq0001.obj, ... (Y-up)
#   OUTDIR/wave.pc2 from the evaluated mesh of every frame (Blender coordinates, Z-up)
#   OUTDIR/info.txt "frames vertices"
import os
import struct
import sys

import bpy

out = sys.argv[sys.argv.index("--") + 1]
os.makedirs(out, exist_ok=True)
FIRST, LAST = 1, 4

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=3, size=2.0)
obj = bpy.context.active_object
wave = obj.modifiers.new("wave", "WAVE")
wave.height = 0.3
wave.width = 0.8
wave.speed = 0.2
scene = bpy.context.scene
scene.frame_start, scene.frame_end = FIRST, LAST

bpy.ops.wm.obj_export(filepath=os.path.join(out, "seq.obj"), export_animation=True,
                      start_frame=FIRST, end_frame=LAST, export_uv=True, export_normals=False,
                      export_materials=False, apply_modifiers=True)

frames = []
for f in range(FIRST, LAST + 1):
    scene.frame_set(f)
    ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    frames.append([v.co[:] for v in ev.data.vertices])
n = len(frames[0])
with open(os.path.join(out, "wave.pc2"), "wb") as fh:
    fh.write(b"POINTCACHE2\0")
    fh.write(struct.pack("<iiffi", 1, n, float(FIRST), 1.0, len(frames)))
    for fr in frames:
        for co in fr:
            fh.write(struct.pack("<3f", *co))
with open(os.path.join(out, "info.txt"), "w") as fh:
    fh.write(f"{len(frames)} {n}\n")
print("files:", sorted(os.listdir(out)))
