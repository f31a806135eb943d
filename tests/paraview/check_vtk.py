# Reads the sample written by tests/paraview/write_sample.c with ParaView (pvpython) and
# compares what ParaView sees with the CSV the writer put next to each frame.
#   pvpython check_vtk.py DIR
# Checks: PVDReader lists the frame times exactly; at each time the fetched dataset is an
# unstructured grid of N VTK_VERTEX cells whose points, id, type, radius and v equal the CSV
# bitwise, with the LIGGGHTS-named arrays (id, type, radius, mass, density, v, omega) plus
# fixed, and TimeValue field data equal to the time; XMLUnstructuredGridReader reads a frame
# and the empty frame; XMLPolyDataReader reads the walls with their cell data.
# Prints one PASS/FAIL line per check, then "N passed, M failed"; exits 1 on any failure.
import csv
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from vtk_read import arrays, check, fetch, open_reader, read, summary  # noqa: E402


def check_frame(ds, rows, t, label):
    n = len(rows)
    ok = ds is not None and ds.IsA("vtkUnstructuredGrid")
    check(ok, label + ": unstructured grid", ds.GetClassName() if ds is not None else "nothing fetched")
    if not ok:
        return
    check(ds.GetNumberOfPoints() == n and ds.GetNumberOfCells() == n, label + ": %d points and cells" % n,
          "got %d points, %d cells" % (ds.GetNumberOfPoints(), ds.GetNumberOfCells()))
    check(all(ds.GetCellType(i) == 1 for i in range(ds.GetNumberOfCells())), label + ": VTK_VERTEX cells")
    pd = arrays(ds.GetPointData())
    want = {"id": 1, "type": 1, "radius": 1, "mass": 1, "density": 1, "v": 3, "omega": 3, "fixed": 1}
    missing = [k for k, c in want.items() if k not in pd or pd[k].GetNumberOfComponents() != c]
    check(not missing, label + ": arrays id type radius mass density v(3) omega(3) fixed", "missing or wrong: %s" % str(missing))
    if missing:
        return
    fd = ds.GetFieldData().GetArray("TimeValue")
    check(fd is not None and fd.GetValue(0) == t, label + ": TimeValue field data", "got %s" % (fd.GetValue(0) if fd else None))
    bad = []
    for i, r in enumerate(rows):
        p = ds.GetPoint(i)
        v = pd["v"].GetTuple3(i)
        if (p != (float(r["x"]), float(r["y"]), float(r["z"])) or int(pd["id"].GetTuple1(i)) != int(r["id"])
                or int(pd["type"].GetTuple1(i)) != int(r["type"]) or pd["radius"].GetTuple1(i) != float(r["radius"])
                or v != (float(r["vx"]), float(r["vy"]), float(r["vz"]))):
            bad.append(int(r["id"]))
    check(not bad, label + ": points, id, type, radius, v equal the CSV bitwise", "differ for ids %s" % str(bad[:5]))


def main(d):
    frames = []
    with open(os.path.join(d, "frames.txt")) as f:
        for line in f:
            t, vtu, csvname = line.split()
            with open(os.path.join(d, csvname)) as c:
                frames.append((float(t), vtu, list(csv.DictReader(c))))

    r = open_reader(os.path.join(d, "run.pvd"))
    times = list(r.TimestepValues)
    check(times == [fr[0] for fr in frames], "pvd: PVDReader lists the %d frame times exactly" % len(frames),
          "got %s" % str(times))
    for t, vtu, rows in frames:
        check_frame(fetch(r, t), rows, t, "pvd t=%.6g" % t)

    t, vtu, rows = frames[-1]
    check_frame(read(os.path.join(d, vtu)), rows, t, "vtu " + vtu)

    ds = read(os.path.join(d, "empty.vtu"))
    check(ds is not None and ds.GetNumberOfPoints() == 0 and ds.GetNumberOfCells() == 0, "vtu empty.vtu: 0 points, 0 cells",
          "got %s" % (ds.GetNumberOfPoints() if ds is not None else None))

    ds = read(os.path.join(d, "walls.vtp"))
    ok = ds is not None and ds.IsA("vtkPolyData") and ds.GetNumberOfCells() == 7 and ds.GetNumberOfPoints() == 28
    check(ok, "vtp walls.vtp: 7 polygons, 28 points",
          "got %s" % str((ds.GetClassName(), ds.GetNumberOfCells(), ds.GetNumberOfPoints()) if ds is not None else None))
    if ok:
        cd = arrays(ds.GetCellData())
        has = all(k in cd for k in ("wall", "sticking", "bounded", "normal", "force"))
        check(has, "vtp walls.vtp: cell data wall sticking bounded normal force", "got %s" % str(sorted(cd)))
        if has:
            idx = [int(cd["wall"].GetTuple1(i)) for i in range(7)]
            stick = [int(cd["sticking"].GetTuple1(i)) for i in range(7)]
            check(idx == list(range(7)) and stick == [1, 0, 0, 0, 0, 1, 0], "vtp walls.vtp: wall indices and sticking flags",
                  "wall %s sticking %s" % (idx, stick))
        check(all(ds.GetCell(i).GetNumberOfPoints() == 4 for i in range(7)), "vtp walls.vtp: every wall a quadrilateral")

    return summary()


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: pvpython check_vtk.py DIR")
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
