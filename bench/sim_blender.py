# Blender's cloth on clothmix's scenes, for the side-by-side benchmark (bench/sim_compare.sh).
#   blender -b -t 1 --factory-startup --python bench/sim_blender.py -- SCENE RES FRAMES
# SCENE is flag, drop, drape or drape_self (the same geometry as scenes/*.toml); cotton preset,
# quality 5. drape_self turns on Blender's cloth self-collision (its defaults: collision quality
# 2, self friction 5) with the scene's self-collision distance (5 mm).
# Prints one line: "blender SCENE RES VERTS MS_PER_FRAME P99_STRAIN_% MAX_STRAIN_% CPU_MS_PER_FRAME".
import math
import sys
import time

import bmesh
import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
scene_name, res, frames = argv[0], int(argv[1]), int(argv[2])

bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.render.fps = 24
sc.frame_start = 1
sc.frame_end = frames


def grid(width, height, n, plane, centred=False):
    # clothmix (x, y, z), Y up, is Blender (x, -z, y). centred: the object origin is the sheet's
    # centre (so that a rotation tilts it about its centre, as the scenes' tilt_degrees does).
    me = bpy.data.meshes.new("cloth")
    verts, faces = [], []
    du, dv = (width / 2, height / 2) if centred else (0.0, 0.0)
    for j in range(n):
        for i in range(n):
            u, v = width * i / (n - 1) - du, height * j / (n - 1) - dv
            verts.append((u, v, 0.0) if plane == "XZ" else (u, 0.0, -v))  # Blender is Z-up
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            faces.append((a, a + 1, a + n + 1, a + n))
    me.from_pydata(verts, [], faces)
    ob = bpy.data.objects.new("cloth", me)
    sc.collection.objects.link(ob)
    return ob


def collider(ob):
    ob.modifiers.new("collision", "COLLISION")


if scene_name == "flag":
    cloth = grid(2.0, 1.2, res, "XY")
    cloth.location = (0.0, 0.0, 2.6)
    vg = cloth.vertex_groups.new(name="pin")
    vg.add([j * res for j in range(res)], 1.0, "REPLACE")
    bpy.ops.object.effector_add(type="WIND", location=(-1.0, 0.0, 2.0))
    wind = bpy.context.object
    wind.rotation_euler = (0.0, math.radians(90), math.radians(14))
    wind.field.strength = 600.0
    wind.field.noise = 2.0
    wind.field.flow = 1.0
elif scene_name == "drop":
    cloth = grid(2.0, 2.0, res, "XZ")
    cloth.location = (-1.0, -1.0, 1.2)
    cloth.rotation_euler = (math.radians(25), math.radians(12), 0.0)
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0, 0, 0))
    collider(bpy.context.object)
elif scene_name == "drape_self":
    # scenes/drape_self.toml: a 1.6 m sheet held vertically (x in [-0.8, 0.8], y from 2.45 down,
    # z = 0.1), tilted 8 degrees about x through its centre, onto a 0.3 m sphere on the ground.
    cloth = grid(1.6, 1.6, res, "XY", centred=True)
    cloth.location = (0.0, -0.1, 2.45 - 0.8)
    cloth.rotation_euler = (math.radians(8), 0.0, 0.0)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.3, location=(0, 0, 0.3), segments=48,
                                         ring_count=24)
    collider(bpy.context.object)
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0, 0, 0))
    collider(bpy.context.object)
elif scene_name == "drape":
    cloth = grid(2.0, 2.0, res, "XZ")
    cloth.location = (-1.0, -1.0, 1.25)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0, 0, 0.5), segments=48,
                                         ring_count=24)
    collider(bpy.context.object)
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0, 0, 0))
    collider(bpy.context.object)
else:
    sys.exit("sim_blender.py: unknown scene {!r} (expected flag, drop, drape or drape_self)"
             .format(scene_name))

mod = cloth.modifiers.new("cloth", "CLOTH")
s = mod.settings
# Blender's "Cotton" preset.
s.quality = 5
s.mass = 0.3
s.air_damping = 1.0
s.tension_stiffness = 15
s.compression_stiffness = 15
s.shear_stiffness = 15
s.bending_stiffness = 0.5
s.tension_damping = 5
s.compression_damping = 5
s.shear_damping = 5
if scene_name == "flag":
    s.vertex_group_mass = "pin"
if scene_name == "drape_self":
    cs = mod.collision_settings
    cs.use_self_collision = True
    cs.self_distance_min = 0.005  # the scene's self_thickness
mod.point_cache.frame_start = 1
mod.point_cache.frame_end = frames

rest = [v.co.copy() for v in cloth.data.vertices]
edges = [(e.vertices[0], e.vertices[1]) for e in cloth.data.edges]
rest_len = [(rest[a] - rest[b]).length for a, b in edges]

strains = []
start = time.perf_counter()
cpu_start = time.process_time()
for f in range(1, frames + 1):
    sc.frame_set(f)
    if f % 4 == 0 or f == frames:
        dg = bpy.context.evaluated_depsgraph_get()
        ev = cloth.evaluated_get(dg)
        me = ev.to_mesh()
        co = [v.co for v in me.vertices]
        strains.extend(abs((co[a] - co[b]).length - l0) / l0 for (a, b), l0 in zip(edges, rest_len))
        ev.to_mesh_clear()
elapsed = time.perf_counter() - start
cpu = time.process_time() - cpu_start
strains.sort()
p99 = strains[int(0.99 * (len(strains) - 1))] if strains else 0.0
# Fields: scene, res, vertices, wall ms/frame, p99 strain %, max strain %, CPU ms/frame (the
# fair figure on a shared machine; includes the strain sampling above).
print("blender {} {} {} {:.2f} {:.3f} {:.3f} {:.2f}".format(scene_name, res, res * res,
                                                          1000.0 * elapsed / (frames - 1),
                                                          100 * p99,
                                                          100 * (strains[-1] if strains else 0.0),
                                                          1000.0 * cpu / (frames - 1)))
