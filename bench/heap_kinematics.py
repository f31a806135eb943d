#!/usr/bin/env python3
"""Heap kinematics from LAMMPS-style dumps, measured the same way for segflux and LIGGGHTS
(bench/compare-heap). Standard library only.

  heap_kinematics.py W SLOPE_DEG T0 T1 DUMP...   prints: n_end alpha_deg v_r frames

For every frame with T0 <= t <= T1 (t from 'ITEM: TIME', else TIMESTEP * dt given by $DT):
the free surface h(x) in bins 2 d_l wide over x = 15 % .. 90 % of W is the height of the
highest particle centre of the bin (of the particles slower than 0.5 m/s, so that the feed
stream and bouncing grains do not count) — alpha is the least-squares slope of h(x), averaged
over the frames; v_r is the least-squares slope in time of the mean of h over the bins (the
whole surface rises at v_r at steady state). Base particles (frozen, type 3) count for h.
"""
import math
import sys


def frames(path):
    with open(path) as f:
        lines = iter(f.read().splitlines())
    t = step = None
    for ln in lines:
        # exact item names: "ITEM: TIME" is a prefix of "ITEM: TIMESTEP"
        if ln.strip() == "ITEM: TIMESTEP":
            step = int(next(lines))
        elif ln.strip() == "ITEM: TIME":
            t = float(next(lines))
        elif ln.startswith("ITEM: NUMBER OF ATOMS"):
            n = int(next(lines))
        elif ln.startswith("ITEM: ATOMS"):
            cols = ln.split()[2:]
            ix, iz = cols.index("x"), cols.index("z")
            iv = [cols.index(c) for c in ("vx", "vy", "vz")]
            rows = [next(lines).split() for _ in range(n)]
            yield t, step, n, [(float(r[ix]), float(r[iz]), math.sqrt(sum(float(r[k]) ** 2 for k in iv))) for r in rows]


def lsq(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx, my


def main(a):
    W, slope, t0, t1 = float(a[0]), float(a[1]), float(a[2]), float(a[3])
    dt = float(__import__("os").environ.get("DT", "2.5e-5"))
    dl = W / 50.0
    nb = int((0.75 * W) // (2 * dl))
    x0 = 0.15 * W
    alphas, ts, hs, n_end, t_end = [], [], [], 0, -1.0
    for path in a[4:]:
        for t, step, n, parts in frames(path):
            if t is None:
                t = step * dt
            if not (t0 - 1e-9 <= t <= t1 + 1e-9):
                continue
            top = [None] * nb
            for x, z, v in parts:
                k = int((x - x0) // (2 * dl))
                if 0 <= k < nb and v < 0.5 and (top[k] is None or z > top[k]):
                    top[k] = z
            xs = [x0 + (k + 0.5) * 2 * dl for k in range(nb) if top[k] is not None]
            zs = [z for z in top if z is not None]
            if len(xs) < 3:
                continue
            s, m = lsq(xs, zs)
            alphas.append(math.degrees(math.atan(-s)))
            ts.append(t)
            hs.append(m)
            if t > t_end:  # the latest frame, whatever order the dumps come in (a glob sorts 98000 after 120000)
                t_end, n_end = t, n
    if len(ts) < 2:
        print("nan nan nan %d" % len(ts))
        return 1
    vr, _ = lsq(ts, hs)
    print("%d %.2f %.4f %d" % (n_end, sum(alphas) / len(alphas), vr, len(ts)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
