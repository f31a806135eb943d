# Reads cg.vtk written by `segflux cg` with ParaView's legacy VTK reader (pvpython) and
# compares it with cg.csv of the same run:
#   pvpython check_cg_vtk.py DIR
# Checks: a structured grid of (nx + 1) x 2 x (nz + 1) points and nx * nz cells; every CSV
# column is a cell array of that name whose values equal the CSV (12 digits; NaN where the
# CSV has nan); flowing and samples are integer arrays; "velocity" is a 3-vector with no
# spanwise component. Prints one PASS/FAIL line per check and "N passed, M failed".
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from vtk_read import check, read, summary  # noqa: E402

d = sys.argv[1]
rows = []
with open(os.path.join(d, "cg.csv")) as f:
    for line in f:
        if line.startswith("#"):
            continue
        if line.startswith("x,"):
            header = line.strip().split(",")
            continue
        rows.append([float(v) for v in line.strip().split(",")])
xs = sorted(set(r[0] for r in rows))
zs = sorted(set(r[1] for r in rows))
nx, nz = len(xs), len(zs)

data = read(os.path.join(d, "cg.vtk"))
check(data.GetClassName() == "vtkStructuredGrid", "ParaView reads a vtkStructuredGrid", data.GetClassName())
ext = data.GetExtent()
dims = (ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1)
check(tuple(dims) == (nx + 1, 2, nz + 1), "dimensions (nx+1, 2, nz+1)", "%s vs %d %d" % (str(dims), nx, nz))
check(data.GetNumberOfCells() == nx * nz == len(rows), "one cell per CSV row", "%d cells, %d rows" % (data.GetNumberOfCells(), len(rows)))
cd = data.GetCellData()
# CSV rows run x-major (all z of the first x first); VTK cells run x fastest
def csv_row(cell):
    k, m = cell % nx, cell // nx
    return rows[k * nz + m]


worst = 0.0
mism = []
for col, name in enumerate(header):
    if name in ("x", "z"):
        continue
    arr = cd.GetArray(name)
    if arr is None:
        mism.append(name + " missing")
        continue
    if name in ("flowing", "samples") and arr.GetDataTypeAsString() != "int":
        mism.append(name + " not int")
    for c in range(data.GetNumberOfCells()):
        v, want = arr.GetValue(c), csv_row(c)[col]
        if math.isnan(want):
            if not math.isnan(v):
                mism.append("%s[%d]" % (name, c))
        elif abs(v - want) > 1e-10 * max(abs(want), 1e-300):
            worst = max(worst, abs(v - want))
            mism.append("%s[%d] %g vs %g" % (name, c, v, want))
check(not mism, "every CSV column is a cell array with the CSV's values", "; ".join(mism[:5]))
vel = cd.GetArray("velocity")
check(vel is not None and vel.GetNumberOfComponents() == 3, "velocity: a 3-vector cell array", "missing")
if vel is not None:
    spanwise = max(abs(vel.GetTuple3(c)[1]) for c in range(data.GetNumberOfCells()))
    check(spanwise == 0.0, "velocity: no spanwise component", str(spanwise))
sys.exit(summary())
