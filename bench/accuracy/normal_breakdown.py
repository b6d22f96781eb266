#!/usr/bin/python3
"""Where a mesh's error lies: by the orientation of the true surface.

    bench/accuracy/normal_breakdown.py RESULT/mesh.ply DATASET

Samples the result and the truth (DATASET/truth/mesh.ply) area-uniformly (400 k points each,
seed 1), keeps the result's samples inside the truth's bounds above the substrate (z > 0)
grown by 10 % per side (the default region of interest of `semfield eval`), and pairs each
with its nearest true sample. For the true surface facing up (n_z > 0.3), sideways and down
(n_z < -0.3) it prints:
- the angle between the paired face normals (orientation-free): each class's share of the
  samples, its mean and median, and its share of the summed error;
- where the result lies: its signed distance along the true outward normal (the simulator
  winds faces counter-clockwise seen from outside), negative inside the true solid, as a
  mean and as the shares of samples more than 0.3 inside and outside (scene units: µm on
  the simulated specimens);
- how well the views could see the true surface there: the best incidence over DATASET's
  views (the least angle between the true normal and the direction to a camera, occlusion
  ignored, so a bound), as a median and as the share at or beyond 60°, where no view's
  pixel enters L_BSE (SPEC §7's θ < 60°).
Needs numpy and scipy (Debian's python3).
"""
import glob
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


def best_incidence(dataset, points, normals):
    """Per point, the least angle (degrees) between its normal and the direction to a view's
    camera: the view's optical axis, reversed (orthographic), or its centre (pinhole)."""
    scene = open(f"{dataset}/scene.yaml").read()
    orthographic = "projection: orthographic" in scene
    best = np.full(len(points), -1.0)
    cameras = sorted(glob.glob(f"{dataset}/camera/*.npz"))
    if not cameras:
        sys.exit(f"{dataset}/camera: no views")
    for path in cameras:
        extrinsic = np.load(path)["extrinsic_mat"]  # world to camera, OpenCV axes
        rotation, translation = extrinsic[:, :3], extrinsic[:, 3]
        if orthographic:
            toward = np.broadcast_to(-rotation[2], points.shape)
        else:
            toward = -rotation.T @ translation - points
            toward = toward / np.linalg.norm(toward, axis=1, keepdims=True)
        best = np.maximum(best, np.sum(normals * toward, axis=1))
    return np.degrees(np.arccos(np.clip(best, -1, 1)))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rng = np.random.default_rng(1)
    dataset = sys.argv[2]
    truth_points, truth_normals = sample(*read_ply(f"{dataset}/truth/mesh.ply"), 400_000, rng)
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
    classes = (("facing up", nz > 0.3), ("sideways", np.abs(nz) <= 0.3),
               ("facing down", nz < -0.3))
    for name, chosen in classes:
        if chosen.any():
            print(f"{name:12s} {chosen.mean():6.1%} of the samples, mean {angle[chosen].mean():6.2f}°, "
                  f"median {np.median(angle[chosen]):6.2f}°, {angle[chosen].sum() / angle.sum():6.1%} "
                  "of the summed error")
    signed = np.sum((points - truth_points[nearest]) * truth_normals[nearest], axis=1)
    print("signed distance along the true outward normal (scene units; negative: inside the solid)")
    for name, chosen in classes:
        if chosen.any():
            print(f"{name:12s} mean {signed[chosen].mean():+.3f}, "
                  f"{np.mean(signed[chosen] < -0.3):6.1%} more than 0.3 inside, "
                  f"{np.mean(signed[chosen] > 0.3):6.1%} more than 0.3 outside")
    incidence = best_incidence(dataset, truth_points[nearest], truth_normals[nearest])
    print("best incidence over the views at the true surface")
    for name, chosen in classes:
        if chosen.any():
            print(f"{name:12s} median {np.median(incidence[chosen]):5.1f}°, "
                  f"{np.mean(incidence[chosen] >= 60):6.1%} at 60° or beyond")


if __name__ == "__main__":
    main()
