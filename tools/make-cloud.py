#!/usr/bin/python3
"""Writes the procedural cloud of assets/volumes: 64³ voxels of fBm value noise under a soft
spherical falloff, over the box [-1, 1]³, as Mitsuba's .vol and (when Debian's python3-openvdb
is installed) as OpenVDB's .vdb with a float grid named `density`.

Deterministic: the noise lattice comes from an integer hash, and the arithmetic is Python's own
double precision, rounded to float32 on writing. Run from the repository's top:

    python3 tools/make-cloud.py            # assets/volumes/cloud.vol (and cloud.vdb)
    python3 tools/make-cloud.py --res 32 --out /tmp/small
"""

import argparse
import math
import struct
import sys

PEAK_DENSITY = 6.0  # extinction (per unit of world length) where the noise is densest
OCTAVES = 4


def lattice(ix, iy, iz, octave):
    """A value in [0, 1) at a lattice point, from an integer hash (no generator state)."""
    h = (ix * 73856093) ^ (iy * 19349663) ^ (iz * 83492791) ^ (octave * 2654435761)
    h &= 0xFFFFFFFF
    h ^= h >> 16
    h = (h * 0x7FEB352D) & 0xFFFFFFFF
    h ^= h >> 15
    h = (h * 0x846CA68B) & 0xFFFFFFFF
    h ^= h >> 16
    return h / 4294967296.0


def smooth(f):
    return f * f * (3.0 - 2.0 * f)


def value_noise(x, y, z, octave):
    ix, iy, iz = math.floor(x), math.floor(y), math.floor(z)
    fx, fy, fz = smooth(x - ix), smooth(y - iy), smooth(z - iz)
    total = 0.0
    for dz in (0, 1):
        wz = fz if dz else 1.0 - fz
        for dy in (0, 1):
            wy = fy if dy else 1.0 - fy
            for dx in (0, 1):
                wx = fx if dx else 1.0 - fx
                total += wx * wy * wz * lattice(ix + dx, iy + dy, iz + dz, octave)
    return total


def fbm(x, y, z):
    total, amplitude, frequency, norm = 0.0, 0.5, 2.0, 0.0
    for octave in range(OCTAVES):
        total += amplitude * value_noise(x * frequency, y * frequency, z * frequency, octave)
        norm += amplitude
        amplitude *= 0.5
        frequency *= 2.0
    return total / norm


def density(x, y, z):
    """The cloud at a point of [-1, 1]³: fBm above a threshold, under a soft falloff."""
    r = math.sqrt(x * x + 1.6 * y * y + z * z)
    t = min(max((0.95 - r) / 0.6, 0.0), 1.0)
    falloff = smooth(t)
    billow = min(max((fbm(x + 3.1, y + 1.7, z + 5.3) - 0.38) * 3.0, 0.0), 1.0)
    return PEAK_DENSITY * falloff * billow


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--res", type=int, default=64)
    parser.add_argument("--out", default="assets/volumes/cloud")
    args = parser.parse_args()
    n = args.res
    values = []
    for k in range(n):
        z = -1.0 + 2.0 * (k + 0.5) / n
        for j in range(n):
            y = -1.0 + 2.0 * (j + 0.5) / n
            for i in range(n):
                x = -1.0 + 2.0 * (i + 0.5) / n
                values.append(density(x, y, z))
    header = b"VOL" + bytes([3]) + struct.pack("<5i", 1, n, n, n, 1)
    header += struct.pack("<6f", -1.0, -1.0, -1.0, 1.0, 1.0, 1.0)
    with open(args.out + ".vol", "wb") as out:
        out.write(header)
        out.write(struct.pack("<%df" % len(values), *values))
    print("wrote %s.vol: %d³ voxels, max %.3f" % (args.out, n, max(values)))
    try:
        import numpy
        import pyopenvdb
    except ImportError:
        print("no pyopenvdb (apt-get install python3-openvdb): the .vdb is not written",
              file=sys.stderr)
        return
    # OpenVDB indexes voxels [x, y, z]; the transform puts voxel centres where the .vol has them.
    array = numpy.ascontiguousarray(
        numpy.array(values, dtype=numpy.float32).reshape((n, n, n)).transpose(2, 1, 0)
    )
    grid = pyopenvdb.FloatGrid()
    grid.copyFromArray(array)
    grid.name = "density"
    voxel = 2.0 / n
    grid.transform = pyopenvdb.createLinearTransform(voxelSize=voxel)
    grid.transform.translate((-1.0 + 0.5 * voxel,) * 3)
    pyopenvdb.write(args.out + ".vdb", grids=[grid])
    print("wrote %s.vdb" % args.out)


if __name__ == "__main__":
    main()
