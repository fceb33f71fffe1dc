"""``make extension``: one extension zip per platform, with OpenCV wheels inside.

Downloads the pinned ``opencv-python-headless`` wheels (``--no-deps``: Blender
ships numpy, and bundling another numpy breaks it) for every platform, stages
the tracked files with the wheels and a manifest that lists them, builds one
zip per platform with Blender's own extension builder (``blender_ext.py
build --split-platforms`` from the bpy wheel) and validates each zip.

Usage: python -m tools.make_extension [--out build/extension] [--platforms linux-x64 ...]
"""

import argparse
import json
import pathlib
import shutil
import subprocess
import sys

from tools.package_alias import ROOT

OPENCV = "opencv-python-headless==4.11.0.86"
# Blender platform → pip platform tags of the abi3 OpenCV wheels.
PLATFORMS = {
    "linux-x64": ["manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "windows-x64": ["win_amd64"],
    "macos-arm64": ["macosx_13_0_arm64", "macosx_11_0_arm64"],
    "macos-x64": ["macosx_13_0_x86_64", "macosx_12_0_x86_64", "macosx_10_15_x86_64"],
}


def manifest_with_wheels(text, wheels, platforms):
    """The manifest text with ``wheels`` and ``platforms`` set (before its first table)."""
    lines, skipping = [], False
    for line in text.splitlines():
        if line.startswith(("wheels =", "platforms =")):
            skipping = line.rstrip().endswith("[")  # a multi-line list runs to its "]"
            continue
        if skipping:
            skipping = line.strip() != "]"
            continue
        lines.append(line)
    first_table = next(i for i, line in enumerate(lines) if line.startswith("["))
    entries = [f"platforms = {json.dumps(list(platforms))}",
               "wheels = [",
               *[f'  "./wheels/{w}",' for w in wheels], "]", ""]
    return "\n".join(lines[:first_table] + entries + lines[first_table:]) + "\n"


def download(platform, dest):
    tags = []
    for tag in PLATFORMS[platform]:
        tags += ["--platform", tag]
    subprocess.run([sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
                    "--only-binary=:all:", "--python-version", "3.11", "--implementation", "cp",
                    *tags, "-d", str(dest), OPENCV], check=True)


def blender_ext():
    import bpy

    return pathlib.Path(bpy.utils.resource_path("LOCAL"), "scripts", "addons_core", "bl_pkg",
                        "cli", "blender_ext.py")


def make(out, platforms):
    out = pathlib.Path(out)
    stage = out / "stage"
    if stage.exists():
        shutil.rmtree(stage)
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    for rel in files:
        target = stage / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, target)
    wheels_dir = stage / "wheels"
    wheels_dir.mkdir()
    for platform in platforms:
        download(platform, wheels_dir)
    wheels = sorted(p.name for p in wheels_dir.glob("*.whl"))
    manifest = stage / "blender_manifest.toml"
    manifest.write_text(manifest_with_wheels(manifest.read_text(), wheels, platforms))
    dist = out / "dist"
    dist.mkdir(parents=True, exist_ok=True)
    tool = blender_ext()
    subprocess.run([sys.executable, str(tool), "build", "--source-dir", str(stage),
                    "--output-dir", str(dist), "--split-platforms"], check=True)
    zips = sorted(dist.glob("eigenmotion-*.zip"))
    for z in zips:
        subprocess.run([sys.executable, str(tool), "validate", str(z)], check=True)
        print(f"built and validated {z} ({z.stat().st_size / 1e6:.1f} MB)")
    return zips


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "build" / "extension"))
    parser.add_argument("--platforms", nargs="+", default=list(PLATFORMS), choices=list(PLATFORMS))
    args = parser.parse_args(argv)
    make(args.out, args.platforms)


if __name__ == "__main__":
    main()
