"""Checks that `cargo test --release` needs no unit of a dependency that `cargo build --release`
(the build of `cargo run --release`) builds with other features: the second README command
then compiles only what tests alone need. Reads both unit graphs (cargo's --unit-graph, through
RUSTC_BOOTSTRAP on the stable toolchain); nothing is compiled. Exit 1 lists the units."""

import json
import os
import subprocess
import sys

env = {**os.environ, "RUSTC_BOOTSTRAP": "1"}


def units(*command):
    out = subprocess.run(["cargo", *command, "--release", "--unit-graph", "-Z", "unstable-options"],
                         env=env, capture_output=True, text=True, check=True).stdout
    found = {}
    for u in json.loads(out)["units"]:
        key = (u["pkg_id"], u["target"]["name"], u["mode"], u["platform"] or "")
        found.setdefault(key, set()).add(tuple(u["features"]))
    return found


built, tested = units("build"), units("test", "--no-run")
split = sorted(k for k in built if k in tested and not built[k] & tested[k])
for pkg, target, mode, _ in split:
    key = (pkg, target, mode, _)
    print(f"{pkg.split('/')[-1]} {target} ({mode}): built with {sorted(built[key])}, tested with {sorted(tested[key])}")
shared = sum(1 for k in tested if k in built and built[k] & tested[k])
print(f"feature split: {len(split)} units differ; the test build reuses {shared} of its {len(tested)} units")
sys.exit(1 if split else 0)
