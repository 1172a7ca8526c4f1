#!/usr/bin/env python3
"""What a convex decomposition of a collision mesh costs per physics step.

Writes three variants of the bundled Mini Cheetah into a scratch folder, each with the
trunk's collision box (0.40 x 0.12 x 0.10 m) replaced by an STL mesh:
  box           the same box as a mesh (one convex hull, as the primitive)
  groove        the box with a 0.06 m wide, 0.05 m deep groove along its top: a concave
                mesh, collided as its hull (which fills the groove)
  groove_parts  the grooved mesh with `[collision] decompose = ["trunk"]`: V-HACD parts
and counts, with callgrind, the instructions of one physics step of `rhyloc sim --gait trot`
on flat ground and on hills (Ir of 2 s minus Ir of 1 s, over 2000 steps; instruction
counts do not depend on the machine's load), beside the bundled robot. It also times the
robot's loading (`rhyloc sim --seconds 0.0005`, median of 5), where the decomposition runs.

Run from the repository after `cargo build --release`:
  python3 scripts/decomposition_cost.py [--bin target/release/rhyloc] [--dir /tmp/rhyloc-decomp]
"""
import argparse
import os
import re
import statistics
import struct
import subprocess
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
TRUNK_BOX = '<box size="0.40 0.12 0.10"/>'


def box(lo, hi):
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    v = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
         (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    faces = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
             (2, 3, 7), (2, 7, 6), (1, 2, 6), (1, 6, 5), (3, 0, 4), (3, 4, 7)]
    return [tuple(v[i] for i in f) for f in faces]


def write_stl(path, tris):
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<3f", 0, 0, 0))
            for p in t:
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def write_robots(d):
    os.makedirs(d, exist_ok=True)
    write_stl(os.path.join(d, "box.stl"), box((-0.2, -0.06, -0.05), (0.2, 0.06, 0.05)))
    groove = (box((-0.2, -0.06, -0.05), (0.2, 0.06, 0.0))
              + box((-0.2, -0.06, 0.0), (0.2, -0.03, 0.05))
              + box((-0.2, 0.03, 0.0), (0.2, 0.06, 0.05)))
    write_stl(os.path.join(d, "groove.stl"), groove)
    urdf = open(os.path.join(REPO, "assets/mini_cheetah.urdf")).read()
    assert urdf.count(TRUNK_BOX) == 1, "the bundled URDF's trunk box changed"
    profile = open(os.path.join(REPO, "assets/robots/mini_cheetah.toml")).read()
    robots = {}
    for name, mesh, decompose in [("box", "box", False), ("groove", "groove", False),
                                  ("groove_parts", "groove", True)]:
        u = os.path.join(d, f"{mesh}.urdf")
        with open(u, "w") as f:
            f.write(urdf.replace(TRUNK_BOX, f'<mesh filename="{mesh}.stl"/>'))
        p = profile.replace('urdf = "../mini_cheetah.urdf"', f'urdf = "{mesh}.urdf"')
        p = p.replace('name = "mini_cheetah"', f'name = "mc_{name}"')
        if decompose:
            p += '\n[collision]\ndecompose = ["trunk"]\n'
        robots[name] = os.path.join(d, f"{name}.toml")
        with open(robots[name], "w") as f:
            f.write(p)
    return robots


def instructions(rhyloc, robot, terrain, seconds):
    args = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", rhyloc, "sim",
            "--terrain", terrain, "--gait", "trot", "--seconds", str(seconds)]
    if robot:
        args += ["--robot", robot]
    err = subprocess.run(args, capture_output=True, text=True, check=True).stderr
    return int(re.search(r"Collected : (\d+)", err).group(1))


def load_ms(rhyloc, robot):
    args = [rhyloc, "sim", "--seconds", "0.0005"] + (["--robot", robot] if robot else [])
    times = []
    for _ in range(5):
        t = time.perf_counter()
        subprocess.run(args, capture_output=True, check=True)
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(REPO, "target/release/rhyloc"))
    ap.add_argument("--dir", default="/tmp/rhyloc-decomp")
    a = ap.parse_args()
    robots = {"bundled (box primitive)": None}
    robots.update(write_robots(a.dir))
    print("robot | instructions per physics step, flat | hills | rhyloc sim start-up (ms)")
    for name, robot in robots.items():
        per_step = [(instructions(a.bin, robot, t, 2) - instructions(a.bin, robot, t, 1)) // 2000
                    for t in ("flat", "hills")]
        print(f"{name} | {per_step[0]} | {per_step[1]} | {load_ms(a.bin, robot):.0f}")


if __name__ == "__main__":
    main()
