#!/usr/bin/env python3
"""Run upstream rapier3d's multibody and joint tests against the vendored, patched copy.

The vendored crate leaves the release's `tests/` out (`vendor/README.md`); this puts back
the ones that exercise what the patch changes, in a copy made in a scratch folder, and runs
them there with `cargo test --release` under the release's own `Cargo.lock`. A test file is
taken when its name contains `multibody` or `joint`, or when it inserts a multibody joint
(`multibody_joints.insert(`): the patch changes the multibody's mass matrix, its
factorisation, its joint-limit rows and the forward kinematics at the start of a step.

Exit 0 if every selected test passes; cargo's failure otherwise.
Run from the repository: `python3 scripts/vendor_upstream_tests.py [--target-dir DIR] [--list]`.
`--target-dir` keeps the build between runs (default: a throwaway folder).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from check_vendor import RELEASE, VENDORED, pristine_source  # noqa: E402

NAME_WORDS = ("multibody", "joint")
INSERTS_MULTIBODY_JOINT = re.compile(r"multibody_joints\s*\.\s*insert\s*\(")


def selected_tests(pristine):
    """The release's test files that exercise the patched multibody code, sorted."""
    tests = os.path.join(pristine, "tests")
    out = []
    for name in sorted(os.listdir(tests)):
        if not name.endswith(".rs"):
            continue
        with open(os.path.join(tests, name)) as f:
            text = f.read()
        if any(w in name for w in NAME_WORDS) or INSERTS_MULTIBODY_JOINT.search(text):
            out.append(name)
    return out


def crate_with_tests(pristine, tests, dest):
    """The vendored crate copied to dest with the selected tests and their [[test]] tables."""
    shutil.copytree(VENDORED, dest)
    os.makedirs(os.path.join(dest, "tests"))
    for t in tests:
        shutil.copy(os.path.join(pristine, "tests", t), os.path.join(dest, "tests", t))
    shutil.copy(os.path.join(pristine, "Cargo.lock"), os.path.join(dest, "Cargo.lock"))
    tables = "".join(
        f'\n[[test]]\nname = "{t[:-3]}"\npath = "tests/{t}"\n' for t in tests
    )
    with open(os.path.join(dest, "Cargo.toml"), "a") as f:
        f.write(tables)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target-dir", help="cargo's target folder (kept between runs)")
    ap.add_argument("--list", action="store_true", help="print the selected tests and stop")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as work:
        pristine = pristine_source(os.path.join(work, "manifest"))
        tests = selected_tests(pristine)
        if args.list:
            print("\n".join(tests))
            return
        crate = os.path.join(work, "rapier3d")
        crate_with_tests(pristine, tests, crate)
        target = os.path.abspath(args.target_dir) if args.target_dir else os.path.join(work, "target")
        print(f"vendor_upstream_tests: {len(tests)} test files of rapier3d {RELEASE} "
              f"against {VENDORED}", flush=True)
        cmd = ["cargo", "test", "--release", "--locked", "--manifest-path",
               os.path.join(crate, "Cargo.toml"), "--target-dir", target]
        for t in tests:
            cmd += ["--test", t[:-3]]
        r = subprocess.run(cmd)
    sys.exit(r.returncode)


if __name__ == "__main__":
    main()
