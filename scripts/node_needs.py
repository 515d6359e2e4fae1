#!/usr/bin/python3
"""What a node needs to run a sweep's cases, read from the build itself: the shared libraries
plant_sim and controller name (readelf -d, found by ldd) and the Debian packages that hold them
here (dpkg -S), then the Python the tasks run. The README's list of a cluster's needs is this script's output.

usage: scripts/node_needs.py [--bin DIR]"""
import argparse
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_plan import BIN  # noqa: E402

EXES = ("plant_sim", "controller")


def libraries(exe):
    r = subprocess.run(["ldd", exe], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"node_needs: ldd {exe}: {r.stderr.strip() or 'not a dynamic executable'}")
    libs = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if "=>" in parts:
            name, path = parts[0], parts[2]
            libs[name] = None if path == "not" else os.path.realpath(path)
    return libs


def needed(exe):
    """The libraries exe names itself (its NEEDED entries): apt brings what they need."""
    r = subprocess.run(["readelf", "-d", exe], capture_output=True, text=True)
    return {line.split("[")[1].split("]")[0] for line in r.stdout.splitlines()
            if "(NEEDED)" in line and "[" in line}


def package_of(path):
    for p in (path, path.replace("/usr/lib/", "/lib/", 1), path.replace("/lib/", "/usr/lib/", 1)):
        r = subprocess.run(["dpkg", "-S", p], capture_output=True, text=True)
        if r.returncode == 0:
            return r.stdout.split(":")[0].strip()
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--bin", default=BIN, help="the build's bin folder (default %(default)s)")
    a = ap.parse_args()
    libs, direct = {}, set()
    for exe in EXES:
        libs.update(libraries(os.path.join(a.bin, exe)))
        direct |= needed(os.path.join(a.bin, exe))
    libs = {k: v for k, v in libs.items() if k in direct or v is None}
    packages, unowned, missing = {}, [], []
    for name, path in sorted(libs.items()):
        if path is None:
            missing.append(name)
            continue
        pkg = package_of(path)
        if pkg is None:
            unowned.append(f"{name} ({path})")
        else:
            packages.setdefault(pkg, []).append(name)
    print(f"Run-time packages of {', '.join(EXES)} (the libraries they name, readelf -d and ldd "
          f"of {a.bin}/...; apt installs what those need):")
    for pkg in sorted(packages):
        print(f"  {pkg}: {' '.join(sorted(packages[pkg]))}")
    for u in unowned:
        print(f"  (no package: {u})")
    print("The tasks' Python: python3 (3.11 or later) with python3-numpy, at the path given to "
          "--python (default: the submitting one); python3-matplotlib only where plots are made "
          "(the collecting node).")
    if missing:
        print("Missing here: " + " ".join(missing), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
