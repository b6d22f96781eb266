#!/usr/bin/python3
"""Whether a reconstruction resolves the simulated particles' fine detail, read from height
profiles as a stylus or an AFM line scan reads them (`semfield profile --truth`).

    bench/accuracy/fine_detail.py ridges RESULT DATASET   # the pollen's reticulate ridges
    bench/accuracy/fine_detail.py steps RESULT DATASET    # SiC's fracture steps

Both read profiles of RESULT/mesh_um.ply and of DATASET's truth along a grid of lines over
the particle's top, the part the tilt series sees best (lines along x and along y, every
`--spacing` µm, within `--extent` µm of the particle's axis); the profiles' files go to
RESULT/profiles/fine_*.

ridges: the ridges (0.45 µm high, 0.24 µm wide at the base) ride on the grain's sphere.
Each profile less its grey opening over `--opening` µm (a flat window wider than a ridge,
narrower than a cell, which keeps the sphere and any straight slope) leaves the ridges;
the truth's spines (3 µm), which the opening does not remove, are masked with a margin.
A true ridge is a local maximum of the truth's residual of at least 0.3 µm; the
reconstruction's height there is its residual's maximum within the ridge's half-width.
A ridge counts as resolved when that is at least half the true height (a half-maximum
criterion); a false ridge is a reconstructed peak of at least 0.225 µm with no true ridge
within 0.3 µm (counted apart where the truth has a lower ridge of 0.1–0.3 µm there: the
truth mesh's 0.19 µm edges alias the ridges). Also printed: the correlation of the two
residuals over every line.

steps: a fracture step's treads are parallel to its facet, which is inclined, so its height
is read as ISO 5436-1 reads a step: two parallel lines fitted to the profile on either side
(`--tread` µm each, the riser's `--gap` µm left out), their separation in z. A true step is
a local maximum of that separation on the truth's profile between `--min-step` and
`--max-step` µm where the lines fit the truth's treads within 0.05 µm rms (no facet edge
inside); the reconstruction's height is the largest of the same sign within 0.3 µm. It
counts as resolved at half the true height or more.

Needs numpy and scipy (Debian's python3). SEMFIELD names the binary.
"""
import argparse
import csv
import os
import subprocess
import sys

import numpy as np
from scipy.ndimage import grey_opening


def lines(extent, spacing):
    offsets = np.arange(-extent, extent + 1e-9, spacing)
    for c in offsets:
        yield f"along_x_y{c:+.1f}", (-extent, c), (extent, c)
        yield f"along_y_x{c:+.1f}", (c, -extent), (c, extent)


def profile(semfield, result, dataset, name, start, end, samples):
    command = [semfield, "profile", result, "--truth", dataset, "--name", name,
               "--from", str(start[0]), str(start[1]), "--to", str(end[0]), str(end[1])]
    if samples:
        command += ["--samples", str(samples)]
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:
        if "misses the mesh" in run.stderr:
            return None
        sys.exit(f"{' '.join(command)} failed:\n{run.stderr}")
    folder = os.path.join(result, "profiles")
    with open(os.path.join(folder, name + ".csv")) as f:
        rows = list(csv.DictReader(f))
    s = np.array([float(r["s_um"]) for r in rows])
    z = np.array([float(r["z_um"]) for r in rows])
    truth = np.array([float(r["truth_z_um"]) for r in rows])
    return s, z, truth


def profiles(args):
    """(s, z, truth) along every line of the grid that meets the result's mesh."""
    for name, start, end in lines(args.extent, args.spacing):
        read = profile(args.semfield, args.result, args.dataset, "fine_" + name, start, end,
                       args.samples)
        if read is not None:
            yield read


def peaks(r, valid, threshold, near):
    """Indices where r ≥ threshold is the largest of r within ±near samples."""
    return [i for i in range(1, len(r) - 1) if valid[i] and r[i] >= threshold
            and r[i] >= np.nanmax(r[max(0, i - near):i + near + 1])]


def residual(z, window):
    """z less its grey opening (NaN where z is NaN or the window meets a gap)."""
    filled = np.where(np.isfinite(z), z, -1e9)
    opened = grey_opening(filled, size=window, mode="nearest")
    out = z - opened
    out[~np.isfinite(z) | (opened < -1e8)] = np.nan
    return out


def ridges(args):
    found, heights, false_ridges, aliased, length = [], [], 0, 0, 0.0
    pairs = []
    for s, z, truth in profiles(args):
        ds = s[1] - s[0]
        window = max(3, int(round(args.opening / ds)) | 1)
        rt, rz = residual(truth, window), residual(z, window)
        spine = np.nan_to_num(rt) > 0.7
        margin = int(round(1.5 / ds))
        mask = np.convolve(spine, np.ones(2 * margin + 1), "same") > 0
        rt[mask] = np.nan
        rz[mask] = np.nan
        both = np.isfinite(rt) & np.isfinite(rz)
        pairs.append((rt[both], rz[both]))
        length += both.sum() * ds
        half, near = int(round(0.12 / ds)), int(round(0.3 / ds))
        true_peaks = peaks(rt, both, 0.3, near)
        for i in true_peaks:
            window_z = rz[max(0, i - half):i + half + 1]
            h = np.nanmax(window_z) if np.isfinite(window_z).any() else 0.0
            heights.append(h / rt[i])
            found.append(h >= 0.5 * rt[i])
        for i in peaks(rz, both, 0.225, near):
            if not any(abs(i - j) <= near for j in true_peaks):
                false_ridges += 1
                aliased += np.nanmax(rt[max(0, i - near):i + near + 1]) >= 0.1
    if not heights:
        sys.exit("no true ridge on any line: is DATASET the pollen?")
    rt = np.concatenate([p[0] for p in pairs])
    rz = np.concatenate([p[1] for p in pairs])
    heights = np.array(heights)
    print(f"{len(heights)} true ridges on {length:.0f} µm of profile")
    print(f"resolved (≥ half the true height): {np.mean(found):.1%}")
    print(f"reconstructed / true height: median {np.median(heights):.2f}, "
          f"quartiles {np.percentile(heights, 25):.2f}–{np.percentile(heights, 75):.2f}")
    print(f"false ridges: {false_ridges} ({false_ridges / length * 10:.2f} per 10 µm), "
          f"{aliased} of them on a true ridge of 0.1–0.3 µm")
    print(f"residual correlation: {np.corrcoef(rt, rz)[0, 1]:.3f}; "
          f"rms residual truth {np.sqrt(np.mean(rt ** 2)):.3f} µm, "
          f"reconstruction {np.sqrt(np.mean(rz ** 2)):.3f} µm")


def parallel_step(s, z, at, tread, gap):
    """ISO 5436-1's step height at `at`: two parallel lines fitted to the treads
    [at - tread, at - gap] and [at + gap, at + tread] (one slope, two offsets); their
    separation in z at `at` and the fit's rms (NaN where either tread lacks surface)."""
    left = (s >= at - tread) & (s <= at - gap) & np.isfinite(z)
    right = (s >= at + gap) & (s <= at + tread) & np.isfinite(z)
    if left.sum() < 5 or right.sum() < 5:
        return np.nan, np.nan
    keep = left | right
    a = np.column_stack([s[keep] - at, left[keep], right[keep]]).astype(float)
    fit, *_ = np.linalg.lstsq(a, z[keep], rcond=None)
    rms = np.sqrt(np.mean((a @ fit - z[keep]) ** 2))
    return fit[2] - fit[1], rms


def steps(args):
    true_heights, found_heights = [], []
    for s, z, truth in profiles(args):
        pitch = 0.05  # µm between the positions a step height is read at
        reach = int(round(0.3 / pitch))
        grid = np.arange(s[0] + args.tread, s[-1] - args.tread, pitch)
        fits = [parallel_step(s, truth, at, args.tread, args.gap) for at in grid]
        h = np.array([f[0] for f in fits])
        rms = np.array([f[1] for f in fits])
        flat = (rms < 0.05) & (np.abs(h) >= args.min_step) & (np.abs(h) <= args.max_step)
        for k in np.flatnonzero(flat):
            near = slice(max(0, k - reach), k + reach + 1)
            if np.abs(h[k]) < np.nanmax(np.abs(h[near])):
                continue
            mine = [parallel_step(s, z, at, args.tread, args.gap)[0] for at in grid[near]]
            mine = [m for m in mine if np.isfinite(m) and np.sign(m) == np.sign(h[k])]
            true_heights.append(abs(h[k]))
            found_heights.append(max(np.abs(mine)) if mine else 0.0)
    if not true_heights:
        sys.exit("no true step on any line: is DATASET the SiC particle?")
    t, r = np.array(true_heights), np.array(found_heights)
    ratio = r / t
    print(f"{len(t)} true step crossings, {t.min():.2f}–{t.max():.2f} µm "
          f"(median {np.median(t):.2f}) between parallel treads")
    print(f"resolved (≥ half the true height, same sign): {np.mean(ratio >= 0.5):.1%}")
    print(f"reconstructed / true height: median {np.median(ratio):.2f}, "
          f"quartiles {np.percentile(ratio, 25):.2f}–{np.percentile(ratio, 75):.2f}; "
          f"median error {np.median(r - t):+.3f} µm")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("kind", choices=["ridges", "steps"])
    parser.add_argument("result")
    parser.add_argument("dataset")
    parser.add_argument("--extent", type=float, default=None,
                        help="half-length of the lines, µm (ridges 12, steps 14)")
    parser.add_argument("--spacing", type=float, default=2.0, help="between lines, µm")
    parser.add_argument("--samples", type=int, default=0, help="points a line (0: profile's)")
    parser.add_argument("--opening", type=float, default=1.0, help="ridges: window, µm")
    parser.add_argument("--min-step", type=float, default=0.2, help="steps: smallest, µm")
    parser.add_argument("--max-step", type=float, default=1.0, help="steps: largest, µm")
    parser.add_argument("--tread", type=float, default=1.0, help="steps: tread fitted, µm")
    parser.add_argument("--gap", type=float, default=0.25, help="steps: riser left out, µm")
    args = parser.parse_args()
    args.semfield = os.environ.get("SEMFIELD", "build/apps/semfield/semfield")
    if args.extent is None:
        args.extent = 12.0 if args.kind == "ridges" else 14.0
    (ridges if args.kind == "ridges" else steps)(args)


if __name__ == "__main__":
    main()
