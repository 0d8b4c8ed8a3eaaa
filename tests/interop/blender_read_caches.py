# Run by Blender: blender -b --factory-startup --python-exit-code 1 --python blender_read_caches.py
#   -- TOPOLOGY.obj CACHE.pc2 CACHE.mdd REFERENCE.npy
# Builds the mesh of TOPOLOGY.obj (written by clothmix with --up z, i.e. Blender coordinates),
# plays each cache through Blender's Mesh Cache modifier, evaluates the depsgraph at every frame and
# compares the positions with REFERENCE.npy (clothmix's Y-up motion, shape (F, V, 3)).
import sys

import bpy
import numpy as np

args = sys.argv[sys.argv.index("--") + 1:]
topology, pc2, mdd, reference = args
TOL = 1e-6


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                verts.append(tuple(float(x) for x in t[1:4]))
            elif t[0] == "f":
                faces.append(tuple(int(x.split("/")[0]) - 1 for x in t[1:]))
    return verts, faces


ref = np.load(reference)  # (F, V, 3), clothmix Y-up
# clothmix (x, y, z) Y-up -> Blender (x, -z, y) Z-up.
expected = np.stack([ref[:, :, 0], -ref[:, :, 2], ref[:, :, 1]], axis=2)
frames, nverts = ref.shape[0], ref.shape[1]

bpy.ops.wm.read_factory_settings(use_empty=True)
verts, faces = read_obj(topology)
assert len(verts) == nverts, f"topology has {len(verts)} vertices, reference {nverts}"
mesh = bpy.data.meshes.new("cloth")
mesh.from_pydata(verts, [], faces)
obj = bpy.data.objects.new("cloth", mesh)
bpy.context.scene.collection.objects.link(obj)

failures = 0
for path, fmt in ((pc2, "PC2"), (mdd, "MDD")):
    mod = obj.modifiers.new("cache", "MESH_CACHE")
    mod.cache_format = fmt
    mod.filepath = path
    mod.frame_start = 0.0
    worst = 0.0
    for f in range(frames):
        bpy.context.scene.frame_set(f)
        dg = bpy.context.evaluated_depsgraph_get()
        ev = obj.evaluated_get(dg)
        co = np.array([v.co[:] for v in ev.data.vertices])
        worst = max(worst, float(np.abs(co - expected[f]).max()))
    print(f"{fmt}: {frames} frames x {nverts} vertices, max |blender - clothmix| = {worst:.3g}")
    if not worst <= TOL:
        print(f"FAIL: Blender's Mesh Cache ({fmt}) does not reproduce clothmix's positions")
        failures += 1
    obj.modifiers.remove(mod)

sys.exit(1 if failures else 0)
