#!/usr/bin/python3
"""Where a mesh's normal error lies: by the orientation of the true surface.

    bench/accuracy/normal_breakdown.py RESULT/mesh.ply DATASET/truth/mesh.ply

Samples both meshes area-uniformly (400 k points each, seed 1), keeps the result's samples
inside the truth's bounds above the substrate (z > 0) grown by 10 % per side (the default
region of interest of `semfield eval`), pairs each with its nearest true sample, and prints
the angle between their face normals (orientation-free) for the true surface facing up
(n_z > 0.3), sideways and down (n_z < -0.3): each class's share of the samples, its mean and
median, and its share of the summed error. Needs numpy and scipy (Debian's python3).
"""
import sys

import numpy as np
from scipy.spatial import cKDTree


def read_ply(path):
    """Vertices and triangles of a binary little-endian PLY as semfield writes it."""
    data = open(path, "rb").read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    if "format binary_little_endian 1.0" not in header:
        sys.exit(f"{path}: not a binary little-endian PLY")
    count = {l.split()[1]: int(l.split()[2]) for l in header if l.startswith("element")}
    vertices = np.frombuffer(data, "<f8", 3 * count["vertex"], end).reshape(-1, 3)
    face = np.dtype([("n", "u1"), ("i", "<i4", 3)])
    faces = np.frombuffer(data, face, count["face"], end + 24 * count["vertex"])
    if np.any(faces["n"] != 3):
        sys.exit(f"{path}: faces must be triangles")
    return vertices, faces["i"]


def sample(vertices, triangles, n, rng):
    """n area-uniform points and their faces' unit normals."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    cross = np.cross(b - a, c - a)
    area = np.linalg.norm(cross, axis=1)
    face = rng.choice(len(triangles), n, p=area / area.sum())
    u, w = rng.random(n), rng.random(n)
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    points = a[face] + u[:, None] * (b - a)[face] + w[:, None] * (c - a)[face]
    return points, cross[face] / area[face, None]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rng = np.random.default_rng(1)
    truth_points, truth_normals = sample(*read_ply(sys.argv[2]), 400_000, rng)
    above = truth_points[truth_points[:, 2] > 1e-3]
    lo, hi = above.min(axis=0), above.max(axis=0)
    lo, hi = lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)
    points, normals = sample(*read_ply(sys.argv[1]), 400_000, rng)
    inside = np.all((points >= lo) & (points <= hi), axis=1)
    points, normals = points[inside], normals[inside]
    _, nearest = cKDTree(truth_points).query(points)
    cosine = np.abs(np.sum(normals * truth_normals[nearest], axis=1))
    angle = np.degrees(np.arccos(np.clip(cosine, 0, 1)))
    nz = truth_normals[nearest, 2]
    print(f"{len(angle)} samples in the region: mean {angle.mean():.2f}°, "
          f"median {np.median(angle):.2f}°")
    for name, chosen in (("facing up", nz > 0.3), ("sideways", np.abs(nz) <= 0.3),
                         ("facing down", nz < -0.3)):
        if chosen.any():
            print(f"{name:12s} {chosen.mean():6.1%} of the samples, mean {angle[chosen].mean():6.2f}°, "
                  f"median {np.median(angle[chosen]):6.2f}°, {angle[chosen].sum() / angle.sum():6.1%} "
                  "of the summed error")


if __name__ == "__main__":
    main()
