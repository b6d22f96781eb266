#!/usr/bin/python3
"""How stiffly L_depth holds a silhouette, in and out: an ideal field (the exact signed
distance of a sphere on a substrate plane) rendered as semfield renders it (SPEC §5's NeuS
alpha at the end of training's cos-anneal ratio 1, fixed step Δ, stratified offsets, D̂ =
Σ wᵢ tᵢ) by rays straight down, scored by SPEC §7's L_depth against the depth of the true
sphere, with L_depth's conf the coarse surface's |cos| (SPEC, `coarse`), 1 (`none`) or
the smaller of that and the rendered normal's (for comparison with the trial of
bench/README.md "Accuracy").

    bench/accuracy/silhouette_stiffness.py [--s 56] [--radius 1.64] [--step 0.0474]

Prints L_depth for the sphere's radius moved by dR around the truth, each mode's minimum and
the loss 0.005 units further in and out, relative to it (training units, the
pollen's: 1 unit ≈ 12.2 µm, radius 1.64 = 20 µm, step 0.0474, s = 56 at the end of its
256-px run and 120 at full size). Rays are spread uniformly over the image, so their
density grows with the distance b from the axis. Needs numpy (Debian's python3).
"""
import argparse

import numpy as np


def neus_alpha(f, cos, step, s):
    """SPEC §5's alpha at cos-anneal ratio 1 (src/semfield/render/neus.h; it matches
    tests/data/neus_alpha.json's anneal-1 cases)."""
    c = np.where(cos < 0, cos, 0.0)  # c = -relu(-cos)
    a = 1 / (1 + np.exp(-s * (f - c * step / 2)))
    b = 1 / (1 + np.exp(-s * (f + c * step / 2)))
    return np.clip((a - b + 1e-5) / (a + 1e-5), 0, 1)


def render(b, radius, substrate, step, s, offsets, start=3.0):
    """D̂ and the rendered normal's |cos| of the ray x = b, y = 0 going down from z = start,
    averaged over the stratified offsets."""
    depths, cosines = [], []
    for offset in offsets:
        t = np.arange(0, start - substrate + 0.5, step) + offset * step
        p = np.stack([np.full_like(t, b), np.zeros_like(t), start - t], -1)
        to_centre = np.linalg.norm(p, axis=-1)
        sphere = to_centre - radius
        plane = p[:, 2] - substrate
        f = np.minimum(sphere, plane)
        n = np.where((sphere < plane)[:, None], p / to_centre[:, None], [0.0, 0.0, 1.0])
        alpha = neus_alpha(f, -n[:, 2], step, s)  # the ray's direction is (0, 0, -1)
        w = alpha * np.concatenate([[1.0], np.cumprod(1 - alpha)[:-1]])
        depths.append((w * t).sum())
        normal = (w[:, None] * n).sum(0)
        cosines.append(abs(normal[2]) / max(np.linalg.norm(normal), 1e-12))
    return np.array(depths), np.mean(cosines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--s", type=float, default=56.0, help="NeuS sharpness")
    parser.add_argument("--radius", type=float, default=1.64)
    parser.add_argument("--step", type=float, default=0.0474)
    parser.add_argument("--offsets", type=int, default=32, help="stratified offsets a ray")
    args = parser.parse_args()
    radius, substrate = args.radius, -0.85 * args.radius  # the pollen sits sunk in
    offsets = (np.arange(args.offsets) + 0.5) / args.offsets
    rays = np.linspace(0.0, 1.05 * radius, 400)
    targets = [3.0 - (np.sqrt(radius ** 2 - b ** 2) if b < radius else substrate) for b in rays]
    coarse = [np.sqrt(max(0.0, 1 - (b / radius) ** 2)) if b < radius else 1.0 for b in rays]
    print(f"s = {args.s:g} (1/s = {1 / args.s:.4f}), step {args.step:g}, radius {radius:g}")
    print("dR       L_depth: coarse    none      smaller |cos|")
    moves = np.round(np.arange(-0.012, 0.0121, 0.001), 4)
    losses = []
    for dR in moves:
        sums = np.zeros(3)
        weights = np.zeros(3)
        for b, target, conf in zip(rays, targets, coarse):
            depths, rendered = render(b, radius + dR, substrate, args.step, args.s, offsets)
            error = np.mean(np.abs(depths - target))
            for k, c in enumerate([conf, 1.0, min(conf, rendered)]):
                w = (0.01 + 0.99 * c) * b
                sums[k] += w * error
                weights[k] += w
        losses.append(sums / weights)
        print(f"{dR:+.4f}   " + "  ".join(f"{x:.6f}" for x in losses[-1]))
    losses = np.array(losses)
    for k, name in enumerate(["coarse", "none", "smaller |cos|"]):
        best = int(np.argmin(losses[:, k]))
        inside, outside = losses[best - 5, k], losses[best + 5, k]
        print(f"{name}: minimum at dR = {moves[best]:+.3f}; 0.005 further in "
              f"{inside / losses[best, k] - 1:+.1%}, 0.005 further out "
              f"{outside / losses[best, k] - 1:+.1%}")


if __name__ == "__main__":
    main()
