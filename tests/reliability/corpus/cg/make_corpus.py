#!/usr/bin/env python3
"""Writes the hostile `segflux cg` inputs of this directory (issue 13 items 8 and 12) from one
small heap-like bed (a lattice under a 22-degree surface, two sizes, shear near the surface):
ok.lammpstrj.gz is the valid control; the others each break one thing. Rerun only to change
the corpus: python3 make_corpus.py"""
import math, zlib

def frame(step, mass_sign=1.0, radius_zero=False, radius_big=False, box_inverted=False):
    t, a = math.tan(math.radians(22)), 4.4e-3
    rows, n = [], 0
    i = 0
    while (i + 0.5) * a < 0.1:
        for j in range(2):
            k = 0
            while True:
                x, y, z = (i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a
                depth = 0.045 - t * x - z
                if depth < 0:
                    break
                typ = 1 + i % 2
                r = 1.8e-3 if typ == 1 else 2.1e-3
                u = 20.0 * max(0.0, 0.01 - depth)
                m = 2500.0 * 4.0 / 3.0 * math.pi * r ** 3
                n += 1
                if n == 7 and radius_zero: r = 0.0
                if n == 7 and radius_big: r = 10.0
                if n == 7: m *= mass_sign
                rows.append("%d %d %.9g %.9g %.9g %.6g 0 %.6g %.4g %.6g" % (n, typ, x, y, z, u * math.cos(math.radians(22)),
                            -u * math.sin(math.radians(22)), r, m))
                k += 1
        i += 1
    box = "0.1 0\n" if box_inverted else "0 0.1\n"
    return ("ITEM: TIME\n%.6g\nITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n%s0 0.0088\n0 0.1\n"
            "ITEM: ATOMS id type x y z vx vy vz radius mass\n" % (step * 2.5e-5, step, n, box) + "\n".join(rows) + "\n")

def gz(frames, cut=None):
    c = zlib.compressobj(9, zlib.DEFLATED, 31)
    out = b""
    marks = []
    for f in frames:
        out += c.compress(f.encode()) + c.flush(zlib.Z_FULL_FLUSH)
        marks.append(len(out))
    out += c.flush()
    if cut == "trailer": return out[:-8]
    if cut == "frame": return out[:marks[0]]
    return out

frames = [frame(40000), frame(42000), frame(44000)]
open("ok.lammpstrj.gz", "wb").write(gz(frames))
open("truncated_trailer.lammpstrj.gz", "wb").write(gz(frames, "trailer"))
open("truncated_at_frame.lammpstrj.gz", "wb").write(gz(frames, "frame"))
open("mass_negative.lammpstrj", "w").write(frame(40000, mass_sign=-1.0))
open("radius_zero.lammpstrj", "w").write(frame(40000, radius_zero=True))
open("radius_10m.lammpstrj", "w").write(frame(40000, radius_big=True))
open("box_inverted.lammpstrj", "w").write(frame(40000, box_inverted=True))
