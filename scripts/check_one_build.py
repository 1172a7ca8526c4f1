#!/usr/bin/env python3
"""Check that `cargo test --release` reuses every unit `cargo build --release` compiles.

Asks cargo for both unit graphs (no compiling: `--unit-graph`, a nightly flag that stable
cargo gives with RUSTC_BOOTSTRAP=1) and lists each unit of the build (package, target,
mode, features, profile, and the same of all its dependencies) that the test build does
not share. A feature a dev-dependency turns on in a crate the library also uses makes the
test build compile that crate, and everything above it, a second time. Exit 1 if any.
Run from the repository: `python3 scripts/check_one_build.py`.
"""
import json
import os
import subprocess
import sys


def unit_graph(args):
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    out = subprocess.run(
        ["cargo", *args, "--release", "--unit-graph", "-Z", "unstable-options"],
        env=env, check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)["units"]


def unit_keys(units):
    memo = {}

    def key(i):
        if i not in memo:
            u = units[i]
            own = (u["pkg_id"], u["target"]["name"], u["mode"], u["platform"],
                   tuple(u["features"]), json.dumps(u["profile"], sort_keys=True))
            memo[i] = (own, tuple(sorted(key(d["index"]) for d in u["dependencies"])))
        return memo[i]

    return [key(i) for i in range(len(units))]


def main():
    build = unit_graph(["build"])
    test = unit_graph(["test", "--no-run"])
    shared = set(unit_keys(test))
    missing = [u for u, k in zip(build, unit_keys(build)) if k not in shared]
    for u in missing:
        print(f"compiled twice: {u['pkg_id']} ({u['target']['name']}, {u['mode']}, "
              f"features {u['features']})")
    print(f"{len(build)} units in `cargo build --release`, {len(missing)} not shared "
          f"with `cargo test --release`")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
