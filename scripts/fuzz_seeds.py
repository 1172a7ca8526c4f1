#!/usr/bin/env python3
"""Seed corpora for the cargo-fuzz targets (`fuzz/`), from the repository's own files.

    python3 scripts/fuzz_seeds.py        # writes fuzz/corpus/TARGET/, then:
    cargo +nightly fuzz run TARGET fuzz/corpus/TARGET -- -max_total_time=3600

Each seed is framed as its target reads it (`src/fuzzing.rs`): `mesh` and `config` take a
first byte that picks the reader. Meshes are a unit cube as binary STL, ASCII STL and OBJ.
"""
import glob
import os
import struct

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "fuzz", "corpus")

CUBE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
FACES = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
         (2, 3, 7), (2, 7, 6), (1, 2, 6), (1, 6, 5), (0, 4, 7), (0, 7, 3)]


def write(target, name, data):
    os.makedirs(os.path.join(OUT, target), exist_ok=True)
    with open(os.path.join(OUT, target, name), "wb") as f:
        f.write(data)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def cube_stl_binary():
    out = b"\0" * 80 + struct.pack("<I", len(FACES))
    for f in FACES:
        out += struct.pack("<3f", 0, 0, 0)
        for i in f:
            out += struct.pack("<3f", *CUBE[i])
        out += b"\0\0"
    return out


def cube_stl_ascii():
    lines = ["solid cube"]
    for f in FACES:
        lines += ["facet normal 0 0 0", " outer loop"]
        lines += [f"  vertex {x} {y} {z}" for x, y, z in (CUBE[i] for i in f)]
        lines += [" endloop", "endfacet"]
    return ("\n".join(lines + ["endsolid cube"]) + "\n").encode()


def cube_obj():
    lines = [f"v {x} {y} {z}" for x, y, z in CUBE]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in FACES]
    return ("\n".join(lines) + "\n").encode()


def main():
    for p in glob.glob(os.path.join(ROOT, "assets", "*.urdf")):
        write("urdf", os.path.basename(p), read(p))
    write("mesh", "cube_binary.stl", b"\0" + cube_stl_binary())
    write("mesh", "cube_ascii.stl", b"\0" + cube_stl_ascii())
    write("mesh", "cube.obj", b"\1" + cube_obj())
    for p in glob.glob(os.path.join(ROOT, "configs", "*.toml")):
        write("config", "config_" + os.path.basename(p), b"\0" + read(p))
    for p in glob.glob(os.path.join(ROOT, "assets", "robots", "*.toml")):
        write("config", "robot_" + os.path.basename(p), b"\1" + read(p))
    write("config", "chain", b"\2" + b'base = "b.toml"\n[ppo]\niterations = 3\n---\n'
          b'base = "./c.toml"\n[env]\nnum_envs = 8\n---\n[env]\nmode = "rhy_inc"\n')
    write("config", "set", b"\3" + b"env.rg_initial_phases=uniform\n[ppo]\niterations = 2\n")
    for p in glob.glob(os.path.join(ROOT, "assets", "policies", "*.safetensors")):
        write("policy", os.path.basename(p), read(p))
    for name, text in [("command", "1,0,0.5"), ("drag", "-20,0@5-10"),
                       ("fault_imu", "imu-drop:0.1"), ("fault_encoder", "encoder-stuck:FR_knee@2"),
                       ("fault_latency", "latency-spike:40@3"),
                       ("schedule", "# t vx vy wz\n0 0 0 0\n2 1.0 0 0\n5, 0.5, 0, 1\n")]:
        write("cli_values", name, text.encode())
    print(f"seeds written under {OUT}")


if __name__ == "__main__":
    main()
