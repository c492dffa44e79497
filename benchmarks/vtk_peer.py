#!/usr/bin/env python3
"""The VTK peer: vtkPointInterpolator with a vtkGaussianKernel (radius footprint) on the same
points, values and queries as pbvo-bench's peers section (peer-*.csv in its output folder). VTK's Gaussian weights are exp(-(s d / R)^2),
normalised by their sum: pbvo's Blinn kernel with beta = s^2 and Eq. (2) with eta = 0 (normalised
everywhere) computes the same field. Prints one JSON object: throughput and agreement."""
import json
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support


def main(out, radius, sharpness):
    data = np.loadtxt(f"{out}/peer-points.csv", delimiter=",")
    source = vtk.vtkPolyData()
    spts = vtk.vtkPoints()
    spts.SetDataTypeToDouble()
    spts.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(data[:, :3]), deep=True))
    source.SetPoints(spts)
    values = numpy_support.numpy_to_vtk(np.ascontiguousarray(data[:, 3]), deep=True)
    values.SetName("v")
    source.GetPointData().AddArray(values)
    q = np.loadtxt(f"{out}/peer-queries.csv", delimiter=",")
    probe = vtk.vtkPolyData()
    pts = vtk.vtkPoints()
    pts.SetDataTypeToDouble()
    pts.SetData(numpy_support.numpy_to_vtk(q, deep=True))
    probe.SetPoints(pts)
    kernel = vtk.vtkGaussianKernel()
    kernel.SetKernelFootprintToRadius()
    kernel.SetRadius(radius)
    kernel.SetSharpness(sharpness)
    locator = vtk.vtkStaticPointLocator()
    locator.SetDataSet(source)
    locator.BuildLocator()
    interp = vtk.vtkPointInterpolator()
    interp.SetInputData(probe)
    interp.SetSourceData(source)
    interp.SetKernel(kernel)
    interp.SetLocator(locator)
    interp.SetNullPointsStrategyToNullValue()
    interp.SetNullValue(0.0)
    start = time.perf_counter()
    interp.Update()
    seconds = time.perf_counter() - start
    ours = np.loadtxt(f"{out}/peer-pbvo-values.csv")
    theirs = numpy_support.vtk_to_numpy(interp.GetOutput().GetPointData().GetArray("v"))
    # VTK's footprint is d <= R and pbvo's d < R: they can differ only for a ball at distance R.
    both = (ours != 0) & (theirs != 0)
    print(json.dumps({
        "implementation": "VTK 9 vtkPointInterpolator + vtkGaussianKernel (radius footprint, static point locator)",
        "queries": int(len(q)), "seconds": seconds, "queries_per_second": len(q) / seconds,
        "max_abs_difference": float(np.max(np.abs(ours - theirs))),
        "coverage_disagreements": int(np.sum((ours != 0) != (theirs != 0))),
        "max_abs_difference_where_both_covered": float(np.max(np.abs(ours[both] - theirs[both]))) if both.any() else 0.0,
        "threads": "VTK SMP backend default",
    }))


if __name__ == "__main__":
    main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]))
