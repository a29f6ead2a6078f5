# Helpers of bench/occlusion_vs_cycles.sh (numpy; images read through OpenImageIO's oiiotool):
#   mask --miss NMKIT_MISS.png --cycles CYCLES.exr --out MASK.npy
#       texels nmkit baked with a hit whose 8 neighbours it baked too, and that Cycles baked (alpha 1)
#       with their 8 neighbours as well: island borders, gutters and misses of either tool left out
#   rmse --mask MASK.npy REFERENCE.exr MAP.exr          RMSE of MAP against REFERENCE over the mask
#   pictures --mask MASK.npy --out PREFIX NMKIT.exr CYCLES.exr
#       PREFIX-side.png (nmkit | Cycles) and PREFIX-diff.png (Cycles - nmkit, x4, grey = 0, masked);
#       prints rmse,mean difference,texels differing by over 0.03,mask texels
#   equal-error TIMINGS.csv OUT.csv
#       for each Cycles point the nmkit ray count of the same RMSE and its times (log-log interpolation
#       between the two nmkit points around it, at the same size), and the speed ratios
import argparse
import csv
import math
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np


def read_channel(path, channel):
    """One channel of an image as float32 rows top to bottom: OpenImageIO's oiiotool writes it as an
    uncompressed 32-bit float TIFF (the floats as they are), read here strip by strip."""
    with tempfile.TemporaryDirectory() as scratch:
        tif = os.path.join(scratch, "c.tif")
        subprocess.run(["oiiotool", path, "--ch", str(channel), "-d", "float", "--compression", "none",
                        "-o", tif], check=True)
        data = open(tif, "rb").read()
    order = {b"II": "<", b"MM": ">"}.get(data[:2])
    if order is None:
        sys.exit(f"{path}: oiiotool's TIFF starts with {data[:4]!r}, expected II or MM")
    (ifd,) = struct.unpack_from(order + "I", data, 4)
    (count,) = struct.unpack_from(order + "H", data, ifd)
    tags = {}
    for i in range(count):
        tag, kind, n, value = struct.unpack_from(order + "HHII", data, ifd + 2 + 12 * i)
        if kind == 3 and n == 1:  # a SHORT sits in the first two bytes of the value field
            (value,) = struct.unpack_from(order + "H", data, ifd + 2 + 12 * i + 8)
        if n > 1 and kind in (3, 4):  # the offset of an array of SHORT (3) or LONG (4)
            value = struct.unpack_from(order + {3: "H", 4: "I"}[kind] * n, data, value)
        tags[tag] = value if isinstance(value, tuple) else (value,)
    width, height = tags[256][0], tags[257][0]
    expected = {258: 32, 259: 1, 277: 1, 339: 3}  # 32 bits, uncompressed, one sample, IEEE float
    for tag, want in expected.items():
        if tags.get(tag, (1,))[0] != want:
            sys.exit(f"{path}: oiiotool's TIFF has tag {tag} = {tags.get(tag)}, expected {want}")
    pixels = b"".join(data[o:o + n] for o, n in zip(tags[273], tags[279]))
    return np.frombuffer(pixels, order + "f4", width * height).reshape(height, width).astype(np.float32)


def interior(valid):
    """valid texels whose 8 neighbours are valid (the image border counts as invalid)."""
    padded = np.pad(valid, 1, constant_values=False)
    h, w = valid.shape
    out = valid.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out &= padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
    return out


def cmd_mask(args):
    # --miss-map: grey (102) baked with a hit, red a miss, dark grey (31) the gutter, black nothing.
    red, green = read_channel(args.miss, 0), read_channel(args.miss, 1)
    hit = (np.abs(red - 0.4) < 0.01) & (np.abs(green - 0.4) < 0.01)
    cycles = read_channel(args.cycles, 3) > 0.5
    mask = interior(hit) & interior(cycles)
    np.save(args.out, mask)
    print(f"mask: {int(mask.sum())} texels (nmkit baked with a hit {int(hit.sum())}, interior "
          f"{int(interior(hit).sum())}; Cycles baked {int(cycles.sum())}, interior {int(interior(cycles).sum())})",
          file=sys.stderr)


def cmd_rmse(args):
    mask = np.load(args.mask)
    ref, test = read_channel(args.reference, 0), read_channel(args.map, 0)
    print(f"{math.sqrt(float(np.mean((test[mask] - ref[mask]) ** 2))):.6f}")


def write_png(path, grey):
    """grey (rows top to bottom, 0..1) as an 8-bit PNG, through oiiotool (a raw PGM in between)."""
    with tempfile.TemporaryDirectory() as scratch:
        pgm = os.path.join(scratch, "p.pgm")
        h, w = grey.shape
        with open(pgm, "wb") as f:
            f.write(f"P5\n{w} {h}\n255\n".encode())
            f.write((np.clip(grey, 0, 1) * 255 + 0.5).astype(np.uint8).tobytes())
        subprocess.run(["oiiotool", pgm, "-o", path], check=True)


def cmd_pictures(args):
    mask = np.load(args.mask)
    nmkit, cycles = read_channel(args.nmkit, 0), read_channel(args.cycles, 0)
    gap = np.ones((mask.shape[0], 8), np.float32)
    write_png(f"{args.out}-side.png", np.hstack([nmkit, gap, cycles]))
    diff = np.where(mask, 0.5 + 4 * (cycles - nmkit), 0.0)
    write_png(f"{args.out}-diff.png", diff)
    d = (cycles - nmkit)[mask]
    outliers = int((np.abs(d) > 0.03).sum())
    print(f"Cycles - nmkit over the mask: mean {d.mean():+.4f}, RMSE {math.sqrt(float(np.mean(d * d))):.4f}, "
          f"p1 {np.percentile(d, 1):+.4f}, p99 {np.percentile(d, 99):+.4f}, {outliers} texels over 0.03",
          file=sys.stderr)
    # for the reference CSV: rmse_between,mean_cycles_minus_nmkit,texels_over_0.03,mask_texels
    print(f"{math.sqrt(float(np.mean(d * d))):.6f},{d.mean():+.6f},{outliers},{int(mask.sum())}")


def log_interp(x, x0, x1, y0, y1):
    """y at x on the straight line through (x0, y0), (x1, y1) in log-log."""
    if x1 == x0:
        return y0
    t = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0))
    return math.exp(math.log(y0) + t * (math.log(y1) - math.log(y0)))


def cmd_equal_error(args):
    rows = list(csv.DictReader(open(args.timings)))
    out = []
    for basis, column in (("common reference", "rmse"), ("own reference", "rmse_vs_own_reference")):
        for c in (r for r in rows if r["tool"] == "cycles" and r[column]):
            nm = sorted((r for r in rows if r["tool"] == "nmkit" and r["size"] == c["size"]),
                        key=lambda r: int(r["rays"]))
            if len(nm) < 2:
                continue
            target = float(c[column])
            errors = [float(r["rmse"]) for r in nm]  # nmkit's reference is its own
            # the consecutive pair whose RMSEs bracket the target; outside the measured range, the
            # nearest end pair (extrapolated, flagged)
            pair, extrapolated = None, False
            for a, b in zip(nm, nm[1:]):
                lo, hi = sorted((float(a["rmse"]), float(b["rmse"])))
                if lo <= target <= hi:
                    pair = (a, b)
                    break
            if pair is None:
                extrapolated = True
                pair = (nm[-2], nm[-1]) if target < min(errors) else (nm[0], nm[1])
            a, b = pair
            ea, eb = float(a["rmse"]), float(b["rmse"])
            ra, rb = int(a["rays"]), int(b["rays"])
            rays = log_interp(target, ea, eb, ra, rb)
            times = {k: log_interp(rays, ra, rb, float(a[k]), float(b[k])) for k in ("whole_wall_s", "bake_s")}
            out.append({"basis": basis, "size": c["size"], "cycles_samples": c["rays"], "rmse": f"{target:.5f}",
                        "nmkit_rays": f"{rays:.1f}", "extrapolated": int(extrapolated),
                        "cycles_whole_wall_s": c["whole_wall_s"], "nmkit_whole_wall_s": f"{times['whole_wall_s']:.3f}",
                        "whole_speedup": f"{float(c['whole_wall_s']) / times['whole_wall_s']:.2f}",
                        "cycles_bake_s": c["bake_s"], "nmkit_bake_s": f"{times['bake_s']:.3f}",
                        "bake_speedup": f"{float(c['bake_s']) / times['bake_s']:.2f}"})
    with open(args.out, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(out[0]) if out else ["basis"])
        writer.writeheader()
        writer.writerows(out)
    print(open(args.out).read().replace(",", "\t"), end="")


def main():
    parser = argparse.ArgumentParser(prog="occlusion_compare.py")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("mask")
    p.add_argument("--miss", required=True)
    p.add_argument("--cycles", required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(run=cmd_mask)
    p = sub.add_parser("rmse")
    p.add_argument("--mask", required=True)
    p.add_argument("reference")
    p.add_argument("map")
    p.set_defaults(run=cmd_rmse)
    p = sub.add_parser("pictures")
    p.add_argument("--mask", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("nmkit")
    p.add_argument("cycles")
    p.set_defaults(run=cmd_pictures)
    p = sub.add_parser("equal-error")
    p.add_argument("timings")
    p.add_argument("out")
    p.set_defaults(run=cmd_equal_error)
    args = parser.parse_args()
    args.run(args)


main()
