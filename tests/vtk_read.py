# The one VTK reader of the Python checks (pvpython): tests/paraview/check_vtk.py and
# tests/cg/check_cg_vtk.py open segflux's VTK files through ParaView's own readers, so that
# what they compare is what a user sees in ParaView. (tests/vtk_read.h is the C tests' reader.)
#   open_reader(path)   the ParaView reader proxy for the file, chosen by its ending:
#                       .pvd PVDReader, .vtu XMLUnstructuredGridReader, .vtp
#                       XMLPolyDataReader, .vtk LegacyVTKReader
#   fetch(proxy[, t])   update the pipeline (at time t) and fetch the dataset to this process;
#                       a multiblock dataset (what a PVD of pieces gives) is replaced by its
#                       first block
#   read(path)          open_reader and fetch in one
#   arrays(attr)        point, cell or field data as {name: array}
#   check, summary      one PASS/FAIL line per check, then "N passed, M failed" (STYLE.md)
import os
import sys

from paraview import servermanager as sm
from paraview import simple

npass = 0
nfail = 0


def check(ok, name, detail=""):
    global npass, nfail
    if ok:
        npass += 1
        print("PASS: " + name)
    else:
        nfail += 1
        print("FAIL: %s (%s)" % (name, detail))
    sys.stdout.flush()


def summary():
    """Prints the counts; returns the exit status (1 on any failure)."""
    print("%d passed, %d failed" % (npass, nfail))
    return 1 if nfail else 0


def open_reader(path):
    ext = os.path.splitext(path)[1]
    if ext == ".pvd":
        return simple.PVDReader(FileName=path)
    if ext == ".vtu":
        return simple.XMLUnstructuredGridReader(FileName=[path])
    if ext == ".vtp":
        return simple.XMLPolyDataReader(FileName=[path])
    if ext == ".vtk":
        return simple.LegacyVTKReader(FileNames=[path])
    raise ValueError("vtk_read: no reader for %s" % path)


def fetch(proxy, t=None):
    if t is None:
        proxy.UpdatePipeline()
    else:
        proxy.UpdatePipeline(t)
    ds = sm.Fetch(proxy)
    if ds is not None and ds.IsA("vtkMultiBlockDataSet") and ds.GetNumberOfBlocks() > 0:
        ds = ds.GetBlock(0)
    return ds


def read(path):
    return fetch(open_reader(path))


def arrays(attr):
    return {attr.GetArrayName(i): attr.GetArray(i) for i in range(attr.GetNumberOfArrays())}
