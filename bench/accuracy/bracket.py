#!/usr/bin/env python3
"""bench/accuracy/bracket.py OUT.obj: a machined-looking test part in µm, never tuned to.

A 44 × 32 × 6 µm base plate with a square 8 µm hole through it, a wall 5 µm thick and 14 µm
tall carrying a shelf that overhangs it by 9 µm, and a round pin (r 4 µm, 10 µm tall): flat
faces, sharp edges, a hole, an overhang that hides the space under it from most views, and
a curved side. Built from closed boxes and a cylinder that touch or overlap (the simulator
ray-casts them; only what a view sees is scored). Simulate with
`semfield simulate --mesh OUT.obj --mesh-unit um -o DIR --size 256 192`.
"""
import math
import sys


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    # Outward-facing triangles of the 6 faces (vertex k: x = k&1, y = k>>1&1, z = k>>2).
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    faces = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return v, faces


def cylinder(cx, cy, r, z0, z1, n=48):
    v = [(cx, cy, z0), (cx, cy, z1)]
    for k in range(n):
        a = 2 * math.pi * k / n
        v += [(cx + r * math.cos(a), cy + r * math.sin(a), z0),
              (cx + r * math.cos(a), cy + r * math.sin(a), z1)]
    faces = []
    for k in range(n):
        b0, t0 = 2 + 2 * k, 3 + 2 * k
        b1, t1 = 2 + 2 * ((k + 1) % n), 3 + 2 * ((k + 1) % n)
        faces += [(0, b1, b0), (1, t0, t1), (b0, b1, t1), (b0, t1, t0)]
    return v, faces


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    parts = [
        # The plate around the hole (x −4…4, y −12…−4), as four boxes.
        box((-22, -16, 0), (-4, 16, 6)),
        box((4, -16, 0), (22, 16, 6)),
        box((-4, -16, 0), (4, -12, 6)),
        box((-4, -4, 0), (4, 16, 6)),
        # The wall and the shelf that overhangs it towards −x.
        box((-20, 2, 6), (-15, 14, 20)),
        box((-20, 2, 20), (-6, 14, 23)),
        # The pin.
        cylinder(12, 6, 4, 6, 16),
    ]
    with open(sys.argv[1], "w") as out:
        base = 1
        for vertices, faces in parts:
            for x, y, z in vertices:
                out.write(f"v {x} {y} {z}\n")
            for a, b, c in faces:
                out.write(f"f {a + base} {b + base} {c + base}\n")
            base += len(vertices)


if __name__ == "__main__":
    main()
