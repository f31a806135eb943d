#!/usr/bin/env python3
"""Helpers for bench/compare-peers (standard library only).

  compare_peers.py make-ini TEMPLATE DATA OUT_INI STEPS THERMO_EVERY OUTDIR
      write a segflux INI for DATA: TEMPLATE with [particles] file, [domain] lo/hi (x, y and
      z lo from DATA's header, z hi kept from TEMPLATE), [run] steps, [output] thermo_every
      and [output] dir replaced
  compare_peers.py record CSV CODE SIZE CORES REPEAT ORDER STEPS WARMUP RC RUNDIR LAST
      parse one run (RUNDIR/run.log, RUNDIR/out/thermo.csv, RUNDIR/rss.RANK written by
      /usr/bin/time -f "%M %U %S", RUNDIR/cpu.txt) and append a row to CSV. Exit status 0:
      fine; 1: failed; 3: other work disturbed it and LAST is 0 (the row is marked
      "disturbed", left out of the summary, and the caller reruns it)
  compare_peers.py summary CSV
      print the table of medians, the segflux/peer ratios and, as the last line,
      ratio_vs_lammps_2cores_100k=<number>

Timing: peers, the 2nd "Loop time of T on P procs for S steps with N atoms" of the log (the
timed run after the untimed warm-up run). segflux runs WARMUP + STEPS steps with
thermo_every = WARMUP; each row of thermo.csv after step WARMUP covers one interval and its
ptps column is n * (steps in the interval) / (wall seconds of the interval), so the timed
seconds are the sum of n * dsteps / ptps over those rows and PTPS = N * STEPS / that sum.
"""
import csv
import os
import re
import statistics
import sys

FIELDS = ["code", "size", "n", "cores", "repeat", "order", "steps", "warmup", "time_s", "ptps",
          "rss_kib_total", "ranks", "bytes_per_particle", "contacts_per_particle", "rebuilds",
          "lost", "cpu_s", "other_cpus", "status", "rundir"]

BUSY = 0.1  # other work above this many CPUs disturbs a run that uses every CPU


def busy_limit(cores):
    """Other work (CPUs) a run on CORES cores tolerates: BUSY when it uses every CPU, else
    the idle CPUs less 0.3 (an unpinned run still gets bumped by other work)."""
    return max(BUSY, (os.cpu_count() or 1) - int(cores) - 0.3)

LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def data_box(path):
    """Box of a LAMMPS data file from its header lines 'lo hi xlo xhi'."""
    box = {}
    with open(path) as f:
        f.readline()  # title
        for line in f:
            w = line.split("#")[0].split()
            if len(w) == 4 and w[2][1:] == "lo" and w[3][1:] == "hi" and w[2][0] in "xyz":
                box[w[2][0]] = (float(w[0]), float(w[1]))
            if w[:1] in (["Atoms"], ["Velocities"], ["Masses"]):
                break
    if sorted(box) != ["x", "y", "z"]:
        sys.exit("compare_peers.py: %s: no complete 'lo hi' box header" % path)
    return box


def make_ini(template, data, out_ini, steps, thermo_every, outdir):
    box = data_box(data)
    lines = open(template).read().splitlines()
    sec = None
    seen = set()
    out = []
    zhi = None
    for line in lines:
        s = line.strip()
        if s.startswith("[") and "]" in s:
            sec = s[1:s.index("]")].strip().lower()
        key = s.split("=", 1)[0].strip().lower() if "=" in s and not s.startswith(("#", ";")) else None
        if sec == "domain" and key == "hi":
            zhi = float(s.split("=", 1)[1].split()[2])
    if zhi is None:
        sys.exit("compare_peers.py: %s: [domain] hi missing" % template)
    repl = {
        ("particles", "file"): os.path.abspath(data),
        ("domain", "lo"): "%.10g %.10g %.10g" % (box["x"][0], box["y"][0], box["z"][0]),
        ("domain", "hi"): "%.10g %.10g %.10g" % (box["x"][1], box["y"][1], zhi),
        ("run", "steps"): str(steps),
        ("output", "thermo_every"): str(thermo_every),
        ("output", "dir"): os.path.abspath(outdir),
    }
    for line in lines:
        s = line.strip()
        if s.startswith("[") and "]" in s:
            sec = s[1:s.index("]")].strip().lower()
        key = s.split("=", 1)[0].strip().lower() if "=" in s and not s.startswith(("#", ";")) else None
        if key is not None and (sec, key) in repl:
            out.append("%s = %s" % (key, repl[(sec, key)]))
            seen.add((sec, key))
        else:
            out.append(line)
    missing = [k for k in repl if k not in seen]
    if missing:
        sys.exit("compare_peers.py: %s lacks %s" % (template, ", ".join("[%s] %s" % k for k in missing)))
    with open(out_ini, "w") as f:
        f.write("\n".join(out) + "\n")


def read_rss(rundir):
    """Sum over processes of the peak RSS (KiB) and the user + system seconds written by
    /usr/bin/time -f "%M %U %S" -o rss.RANK; returns (kib, cpu_s, count)."""
    total, cpu, ranks = 0, 0.0, 0
    for name in sorted(os.listdir(rundir)):
        if not re.fullmatch(r"rss\.\d+", name):
            continue
        lines = [l.split() for l in open(os.path.join(rundir, name)) if l.strip()]
        if lines and len(lines[-1]) == 3 and lines[-1][0].isdigit():
            total += int(lines[-1][0])
            cpu += float(lines[-1][1]) + float(lines[-1][2])
            ranks += 1
    return (total, cpu, ranks) if ranks else (None, None, 0)


def parse_peer(log):
    loops, builds = [], []
    cn = None
    lines = open(log, errors="replace").read().splitlines()
    for k, line in enumerate(lines):
        m = LOOP.match(line)
        if m:
            loops.append((float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))))
        if line.startswith("Neighbor list builds"):
            builds.append(int(line.split("=")[1]))
        w = line.split()
        if w[:1] == ["Step"] and any("cnall" in x for x in w) and k + 1 < len(lines):
            col = [i for i, x in enumerate(w) if "cnall" in x][0]
            v = lines[k + 1].split()
            if len(v) == len(w):
                cn = float(v[col])
    if len(loops) < 2:
        raise ValueError("%s: fewer than 2 'Loop time' lines" % log)
    t, nproc, steps, atoms = loops[1]
    return dict(time_s=t, n=atoms, steps=steps, contacts_per_particle=cn,
                rebuilds=builds[1] if len(builds) > 1 else None, lost=None)


def parse_segflux(thermo, warmup, steps):
    rows = list(csv.DictReader(open(thermo)))
    if not rows:
        raise ValueError("%s: no thermo rows" % thermo)
    t = 0.0
    done = 0
    n0 = int(rows[0]["n"])
    prev_step, reb_at_warm = 0, 0
    for r in rows:
        s = int(r["step"])
        if s <= warmup:
            n0, reb_at_warm = int(r["n"]), int(r["rebuilds"])
        else:
            ptps = float(r["ptps"])
            if not ptps > 0:
                raise ValueError("%s: step %d has ptps %s" % (thermo, s, r["ptps"]))
            t += int(r["n"]) * (s - prev_step) / ptps
            done += s - prev_step
        prev_step = s
    if done != steps:
        raise ValueError("%s: timed rows cover %d steps, expected %d" % (thermo, done, steps))
    last = rows[-1]
    return dict(time_s=t, n=n0, steps=done,
                contacts_per_particle=2.0 * int(last["contacts"]) / int(last["n"]),
                rebuilds=int(last["rebuilds"]) - reb_at_warm, lost=int(last["lost"]))


def other_cpus(rundir, own_cpu_s):
    """CPUs kept busy by other work during the run: RUNDIR/cpu.txt holds the first line of
    /proc/stat and the wall clock (s) before and after the run; the machine's busy CPU time
    over that window minus the run's own user + system time, divided by the wall time."""
    try:
        lines = open(os.path.join(rundir, "cpu.txt")).read().splitlines()
        hz = float(lines[4])
        s0 = [int(x) for x in lines[0].split()[1:]]
        s1 = [int(x) for x in lines[2].split()[1:]]
        wall = float(lines[3]) - float(lines[1])
    except (OSError, ValueError, IndexError):
        return None
    busy = lambda v: sum(v[:8]) - v[3] - v[4]  # all but idle and iowait
    if own_cpu_s is None or not wall > 0:
        return None
    # 0.05 s of slack: jiffy granularity and the launcher's own start-up
    return max(0.0, ((busy(s1) - busy(s0)) / hz - own_cpu_s - 0.05) / wall)


def record(csvpath, code, size, cores, repeat, order, steps, warmup, rc, rundir, last):
    steps, warmup = int(steps), int(warmup)
    row = dict(code=code, size=size, cores=cores, repeat=repeat, order=order, steps=steps,
               warmup=warmup, rundir=rundir, status="ok")
    try:
        if rc != "0":
            raise ValueError("exit status %s (see %s/run.log)" % (rc, rundir))
        if code == "segflux":
            res = parse_segflux(os.path.join(rundir, "out", "thermo.csv"), warmup, steps)
        else:
            res = parse_peer(os.path.join(rundir, "run.log"))
            if res["steps"] != steps:
                raise ValueError("timed run has %d steps, expected %d" % (res["steps"], steps))
        row.update(res)
        row["ptps"] = row["n"] * row["steps"] / row["time_s"]
    except (OSError, ValueError, KeyError, IndexError, ZeroDivisionError) as e:
        row["status"] = "failed: %s" % str(e).replace(",", ";")
        print("compare-peers: %s %s %s cores repeat %s: %s" % (code, size, cores, repeat, row["status"]),
              file=sys.stderr)
    rss, cpu, ranks = read_rss(rundir)
    row["rss_kib_total"], row["ranks"], row["cpu_s"] = rss, ranks, cpu
    row["other_cpus"] = other_cpus(rundir, cpu)
    disturbed = row["status"] == "ok" and row["other_cpus"] is not None and row["other_cpus"] > busy_limit(cores)
    if disturbed and last == "0":
        row["status"] = "disturbed"
    if rss is not None and row.get("n"):
        row["bytes_per_particle"] = rss * 1024.0 / row["n"]
    new = not os.path.exists(csvpath) or os.path.getsize(csvpath) == 0
    with open(csvpath, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow({k: fmt(row.get(k)) for k in FIELDS})
    if row["status"] in ("ok", "disturbed"):
        busy = ""
        if disturbed:
            busy = " [other work used %.2f CPU(s) meanwhile%s]" % (
                row["other_cpus"], ": rerun" if row["status"] == "disturbed" else "; kept, last try")
        print("  %-8s %5s %d core(s) r%s: %.3g PTPS (%.2f s), %s KiB RSS over %d process(es)%s"
              % (code, size, int(cores), repeat, row["ptps"], row["time_s"],
                 rss if rss is not None else "?", ranks, busy))
    return {"ok": 0, "disturbed": 3}.get(row["status"], 1)


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "%.6g" % v
    return str(v)


def size_key(s):
    m = re.match(r"(\d+)", s)
    return int(m.group(1)) if m else 0


def summary(csvpath):
    rows = [r for r in csv.DictReader(open(csvpath))]
    groups = {}
    failed = 0
    rerun = 0
    for r in rows:
        if r["status"] == "disturbed":
            rerun += 1
            continue
        if r["status"] != "ok":
            failed += 1
            continue
        groups.setdefault((r["size"], int(r["cores"]), r["code"]), []).append(r)
    order = {"segflux": 0, "lammps": 1, "liggghts": 2}
    keys = sorted(groups, key=lambda k: (size_key(k[0]), k[1], order.get(k[2], 9), k[2]))
    med = {}

    def fl(r, k):
        return float(r[k]) if r[k] != "" else None

    def mid(vals):
        vals = [v for v in vals if v is not None]
        return statistics.median(vals) if vals else None

    steps = sorted({r["steps"] for r in rows})
    warm = sorted({r["warmup"] for r in rows})
    reps = max((len(v) for v in groups.values()), default=0)
    busy = [r for r in rows if r["status"] == "ok" and r.get("other_cpus")
            and float(r["other_cpus"]) > busy_limit(r["cores"])]
    print("")
    print("Timed steps %s after %s warm-up steps; medians over up to %d repeat(s); %d failed run(s);"
          " %d run(s) disturbed by other work and rerun." % ("/".join(steps), "/".join(warm), reps, failed, rerun))
    if busy:
        print("WARNING: during %d kept run(s) other work kept more CPUs busy than the run left idle"
              " (column other_cpus of the CSV) even after the reruns: their timings are suspect."
              % len(busy))
    print("")
    print("| code | N | cores | runs | PTPS median | PTPS min | PTPS max | peak RSS bytes/particle"
          " | contacts/particle | rebuilds/1000 steps | other CPUs busy (max) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for k in keys:
        rs = groups[k]
        p = [float(r["ptps"]) for r in rs]
        m = statistics.median(p)
        med[k] = m
        bpp = mid([fl(r, "bytes_per_particle") for r in rs])
        cn = mid([fl(r, "contacts_per_particle") for r in rs])
        rb = mid([fl(r, "rebuilds") * 1000.0 / float(r["steps"]) if r["rebuilds"] != "" else None for r in rs])
        oc = [fl(r, "other_cpus") for r in rs if r.get("other_cpus", "") != ""]
        print("| %s | %s | %d | %d | %.3g | %.3g | %.3g | %s | %s | %s | %s |"
              % (k[2], rs[0]["n"], k[1], len(rs), m, min(p), max(p),
                 "%.0f" % bpp if bpp is not None else "-", "%.2f" % cn if cn is not None else "-",
                 "%.1f" % rb if rb is not None else "-", "%.2f" % max(oc) if oc else "-"))
    # marginal memory per particle between the smallest and largest size
    sizes = sorted({k[0] for k in keys}, key=size_key)
    if len(sizes) >= 2:
        a, b = sizes[0], sizes[-1]
        lines = []
        for (s, c, code) in keys:
            if s != b or (a, c, code) not in groups:
                continue
            ra, rb_ = groups[(a, c, code)], groups[(b, c, code)]
            ma = mid([fl(r, "rss_kib_total") for r in ra])
            mb = mid([fl(r, "rss_kib_total") for r in rb_])
            na, nb = int(ra[0]["n"]), int(rb_[0]["n"])
            if ma is not None and mb is not None and nb != na:
                lines.append("| %s | %d | %.0f |" % (code, c, (mb - ma) * 1024.0 / (nb - na)))
        if lines:
            print("")
            print("Marginal memory, (RSS(%s) - RSS(%s)) / (N(%s) - N(%s)), which removes each code's fixed"
                  " cost (executable, libraries, MPI):" % (b, a, b, a))
            print("")
            print("| code | cores | bytes/particle |")
            print("|---|---|---|")
            for l in lines:
                print(l)
    print("")
    print("| N | cores | segflux/LAMMPS | segflux/LIGGGHTS |")
    print("|---|---|---|---|")
    pairs = sorted({(k[0], k[1]) for k in keys}, key=lambda k: (size_key(k[0]), k[1]))
    for (s, c) in pairs:
        sf = med.get((s, c, "segflux"))
        la = med.get((s, c, "lammps"))
        li = med.get((s, c, "liggghts"))
        n = groups[[k for k in keys if k[0] == s and k[1] == c][0]][0]["n"]
        print("| %s | %d | %s | %s |" % (n, c, "%.2f" % (sf / la) if sf and la else "-",
                                         "%.2f" % (sf / li) if sf and li else "-"))
    print("")
    print("runs: %s" % os.path.abspath(csvpath))
    sf = med.get(("100k", 2, "segflux"))
    la = med.get(("100k", 2, "lammps"))
    print("ratio_vs_lammps_2cores_100k=%s" % ("%.4g" % (sf / la) if sf and la else "nan"))
    return 0


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    cmd = argv[1]
    if cmd == "make-ini" and len(argv) == 8:
        make_ini(argv[2], argv[3], argv[4], int(argv[5]), int(argv[6]), argv[7])
        return 0
    if cmd == "record" and len(argv) == 13:
        return record(*argv[2:13])
    if cmd == "summary" and len(argv) == 3:
        return summary(argv[2])
    sys.exit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
