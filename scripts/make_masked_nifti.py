#!/usr/bin/python3
"""Writes a NIfTI-1 volume with NaN outside a brain mask, as SPM and FSL write masked images.

Reads the MRI head of mricron-data (ch2.nii.gz: NIfTI-1, uint8, an sform in MNI millimetres) and
writes the same voxels as float32 with NaN outside an ellipsoid around the brain, given in the
file's millimetres through its sform (centre (0, -17, 15), semi-axes 68, 87, 63 mm), keeping the
header's sform and qform. Usage: make_masked_nifti.py IN.nii.gz OUT.nii.gz
"""
import gzip
import struct
import sys

import numpy as np


def main(source, target):
    data = gzip.open(source).read()
    header = bytearray(data[:348])
    if struct.unpack_from("<i", header, 0)[0] != 348:
        sys.exit(f"{source}: not a little-endian NIfTI-1 file")
    dims = struct.unpack_from("<8h", header, 40)
    datatype = struct.unpack_from("<h", header, 70)[0]
    offset = int(struct.unpack_from("<f", header, 108)[0])
    if dims[0] != 3 or datatype != 2:
        sys.exit(f"{source}: expected a 3-D uint8 volume, got dim {dims[:4]} datatype {datatype}")
    nx, ny, nz = dims[1:4]
    voxels = np.frombuffer(data[offset:offset + nx * ny * nz], dtype=np.uint8)
    values = voxels.reshape(nz, ny, nx).astype(np.float32)  # [k, j, i], x fastest
    if struct.unpack_from("<h", header, 254)[0] <= 0:
        sys.exit(f"{source}: no sform to place the mask in millimetres")
    srow = np.array(struct.unpack_from("<12f", header, 280), dtype=np.float64).reshape(3, 4)
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    ijk1 = np.stack([i, j, k, np.ones_like(i)], axis=-1).astype(np.float64)
    mm = ijk1 @ srow.T
    centre, axes = np.array([0.0, -17.0, 15.0]), np.array([68.0, 87.0, 63.0])
    inside = (((mm - centre) / axes) ** 2).sum(axis=-1) <= 1.0
    values[~inside] = np.nan
    struct.pack_into("<h", header, 70, 16)  # DT_FLOAT32
    struct.pack_into("<h", header, 72, 32)  # bitpix
    struct.pack_into("<f", header, 108, 352.0)  # vox_offset
    struct.pack_into("<ff", header, 112, 1.0, 0.0)  # scl_slope, scl_inter
    with gzip.open(target, "wb") as out:
        out.write(bytes(header) + b"\0\0\0\0" + values.astype("<f4").tobytes())
    print(f"{target}: {nx} x {ny} x {nz} float32, {int((~inside).sum())} NaN voxels outside "
          f"the mask, {int(inside.sum())} inside")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
