#!/usr/bin/env python3
"""Check that `vendor/rapier3d` is the crates.io release plus `vendor/rapier3d-multibody.patch`.

The pristine crate comes through cargo from the registry: a throwaway manifest depending on
`rapier3d = "=RELEASE"` and `cargo metadata` (which fetches it) give its source directory.
From a copy of it the script removes what the vendored copy leaves out (the `tests/` and
`examples/` folders, their `[[test]]` and `[[example]]` tables in `Cargo.toml`, and cargo's
own `Cargo.lock`, `Cargo.toml.orig` and `.cargo-ok`), applies the patch, and compares the
result with `vendor/rapier3d` file by file. The one file the vendored copy adds is
`LICENSE-APACHE`, the licence text the release names but does not ship.

Exit 0 if they match; 1 with the differing files listed otherwise.
Run from the repository: `python3 scripts/check_vendor.py`.
"""
import filecmp
import json
import os
import shutil
import subprocess
import sys
import tempfile

RELEASE = "0.36.1"
VENDORED = os.path.join("vendor", "rapier3d")
PATCH = os.path.join("vendor", "rapier3d-multibody.patch")
# What the vendored copy leaves out of the release.
REMOVED_DIRS = ["tests", "examples"]
REMOVED_FILES = ["Cargo.lock", "Cargo.toml.orig", ".cargo-ok"]
REMOVED_TABLES = ["[[test]]", "[[example]]"]
# What it adds, and the line the added file must start with.
ADDED_FILES = {"LICENSE-APACHE": "Apache License"}


def pristine_source(work):
    """The registry's unpacked source of rapier3d RELEASE (fetched if absent)."""
    os.makedirs(os.path.join(work, "src"))
    with open(os.path.join(work, "Cargo.toml"), "w") as f:
        f.write(
            '[package]\nname = "vendor-check"\nversion = "0.0.0"\nedition = "2021"\n\n'
            f'[dependencies]\nrapier3d = "={RELEASE}"\n'
        )
    open(os.path.join(work, "src", "lib.rs"), "w").close()
    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--manifest-path",
         os.path.join(work, "Cargo.toml")],
        check=True, capture_output=True, text=True,
    ).stdout
    for p in json.loads(out)["packages"]:
        if p["name"] == "rapier3d" and p["version"] == RELEASE:
            return os.path.dirname(p["manifest_path"])
    sys.exit(f"check_vendor: cargo did not resolve rapier3d {RELEASE}")


def strip_tables(manifest_text):
    """The manifest without its REMOVED_TABLES (each with the blank line after it)."""
    kept, skipping = [], False
    for line in manifest_text.splitlines(keepends=True):
        if line.startswith("["):
            skipping = line.strip() in REMOVED_TABLES
        if not skipping:
            kept.append(line)
    return "".join(kept)


def expected_tree(pristine, dest):
    """The release as vendored: what is left out removed, the patch applied."""
    shutil.copytree(
        pristine, dest, ignore=shutil.ignore_patterns(*REMOVED_DIRS, *REMOVED_FILES)
    )
    manifest = os.path.join(dest, "Cargo.toml")
    with open(manifest) as f:
        text = strip_tables(f.read())
    with open(manifest, "w") as f:
        f.write(text)
    with open(PATCH) as f:
        r = subprocess.run(
            ["patch", "-p1", "--forward", "--no-backup-if-mismatch", "-d", dest],
            stdin=f, capture_output=True, text=True,
        )
    if r.returncode != 0:
        sys.exit(f"check_vendor: {PATCH} does not apply to rapier3d {RELEASE}:\n{r.stdout}{r.stderr}")


def files_under(root):
    out = set()
    for d, _, names in os.walk(root):
        for n in names:
            out.add(os.path.relpath(os.path.join(d, n), root))
    return out


def compare(expected, vendored):
    """One line per file that differs, is missing or is extra."""
    want, have = files_under(expected), files_under(vendored)
    problems = [f"missing from {VENDORED}: {p}" for p in sorted(want - have)]
    for p in sorted(have - want):
        head = ADDED_FILES.get(p)
        if head is None:
            problems.append(f"not in the release or the patch: {VENDORED}/{p}")
            continue
        with open(os.path.join(vendored, p), errors="replace") as f:
            if head not in f.read(200):
                problems.append(f"{VENDORED}/{p} does not start with {head!r}")
    for p in sorted(want & have):
        if not filecmp.cmp(os.path.join(expected, p), os.path.join(vendored, p), shallow=False):
            problems.append(f"differs from the release plus the patch: {VENDORED}/{p}")
    return problems


def main():
    with tempfile.TemporaryDirectory() as work:
        pristine = pristine_source(os.path.join(work, "manifest"))
        expected = os.path.join(work, "expected")
        expected_tree(pristine, expected)
        problems = compare(expected, VENDORED)
    if problems:
        print("\n".join(problems))
        print(f"check_vendor: {VENDORED} is not rapier3d {RELEASE} plus {PATCH} "
              f"({len(problems)} file(s)); regenerate the patch with `diff -ruN` or undo the edit")
        sys.exit(1)
    print(f"check_vendor: {VENDORED} is rapier3d {RELEASE} plus {PATCH}")


if __name__ == "__main__":
    main()
