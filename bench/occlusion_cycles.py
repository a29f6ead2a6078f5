# Blender Cycles' ambient-occlusion bake of a high-poly onto a low-poly's uv layout, the counterpart of
# `nmkit bake LOW HIGH --occlusion RAYS --occlusion-out ao.exr` for bench/occlusion_vs_cycles.sh:
#   blender -b --factory-startup --python-exit-code 1 --python bench/occlusion_cycles.py -- \
#       --low LOW.obj --high HIGH.obj --size 256 --samples 64 --out ao.exr [--threads 2]
#       [--extrusion D] [--ao-distance D]
# Cycles on the CPU with a fixed thread count, no denoising (Debian's Blender has no OpenImageDenoise:
# with it on a bake is all zeros), AO bake selected to active (HIGH selected, LOW active), margin 0, into
# a float RGBA image saved as OpenEXR (raw floats, no view transform): AO in RGB, alpha 1 where baked and
# 0 where the uv layout does not reach. Prints {"bake": seconds of bpy.ops.object.bake alone, ...} as
# one JSON line on stdout (the whole process is timed from outside).
import argparse
import json
import sys
import time

import bpy


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="occlusion_cycles.py")
    parser.add_argument("--low", required=True)
    parser.add_argument("--high", required=True)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--samples", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", required=True, help="OpenEXR file of the baked map")
    # The low-poly lies within ~1e-3 of the scan (0.155 x 0.153 x 0.120 units): the cage ray starts this
    # far out along the low-poly normal and is cast inwards; nmkit casts both ways from the surface.
    parser.add_argument("--extrusion", type=float, default=0.004)
    # nmkit's occlusion rays are unbounded; 100 units is ~500 bunny diagonals, i.e. unbounded too.
    parser.add_argument("--ao-distance", type=float, default=100.0)
    return parser.parse_args(argv)


def import_obj(path):
    before = set(bpy.data.objects)
    # Forward +Y, up +Z: Blender's own axes, so the file's coordinates are kept as they are.
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    (obj,) = set(bpy.data.objects) - before
    return obj


def main():
    args = parse_args()
    for obj in list(bpy.data.objects):  # the factory scene's cube would occlude everything
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    high = import_obj(args.high)
    low = import_obj(args.low)
    # The scan has no normals: smooth shading interpolates vertex normals, as nmkit does.
    high.data.polygons.foreach_set("use_smooth", [True] * len(high.data.polygons))
    high.data.update()

    image = bpy.data.images.new("cycles_ao", args.size, args.size, alpha=True, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    image.generated_color = (0, 0, 0, 0)
    material = bpy.data.materials.new("bake_target")
    material.use_nodes = True
    node = material.node_tree.nodes.new("ShaderNodeTexImage")
    node.image = image
    material.node_tree.nodes.active = node
    low.data.materials.clear()
    low.data.materials.append(material)

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.render.threads_mode = "FIXED"
    scene.render.threads = args.threads
    scene.cycles.samples = args.samples
    scene.cycles.use_adaptive_sampling = False  # exactly N samples per texel, as nmkit's N rays
    scene.cycles.use_denoising = False
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    scene.world.light_settings.distance = args.ao_distance

    bpy.ops.object.select_all(action="DESELECT")
    high.select_set(True)
    low.select_set(True)
    bpy.context.view_layer.objects.active = low

    start = time.perf_counter()
    bpy.ops.object.bake(type="AO", use_selected_to_active=True, cage_extrusion=args.extrusion,
                        max_ray_distance=0.0, margin=0, target="IMAGE_TEXTURES", use_clear=False)
    bake = time.perf_counter() - start

    start = time.perf_counter()
    image.filepath_raw = args.out
    image.file_format = "OPEN_EXR"
    image.save()
    write = time.perf_counter() - start
    print(json.dumps({"tool": "cycles", "size": args.size, "samples": args.samples, "threads": args.threads,
                      "extrusion": args.extrusion, "ao_distance": args.ao_distance,
                      "stages": {"bake": bake, "write": write}}))
    sys.stdout.flush()


main()
