#!/usr/bin/python3
"""Every C++ source of the project is formatted by its .clang-format.

  check_format.py CLANG_FORMAT SOURCE_DIR

Lists the tracked C++ files (git ls-files, or a walk of include/ src/ tests/
benchmarks/ outside a git checkout), runs CLANG_FORMAT on each and fails
naming every file whose formatted text differs, with the first differing
line. Fix with `clang-format-14 -i FILE` (or scripts/format.sh).
"""
import os
import subprocess
import sys

FOLDERS = ("include", "src", "tests", "benchmarks")
SUFFIXES = (".cpp", ".hpp", ".h", ".cc", ".hpp.in")


def sources(root):
    try:
        out = subprocess.run(["git", "-C", root, "ls-files", "--", *FOLDERS],
                             check=True, capture_output=True, text=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        out = []
        for folder in FOLDERS:
            for d, _, files in os.walk(os.path.join(root, folder)):
                out += [os.path.relpath(os.path.join(d, f), root) for f in files]
    return sorted(f for f in out if f.endswith(SUFFIXES))


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    clang_format, root = sys.argv[1], sys.argv[2]
    files = sources(root)
    if len(files) < 100:
        sys.exit(f"check_format: only {len(files)} C++ files under {root}: not the project")
    bad = []
    for rel in files:
        path = os.path.join(root, rel)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        formatted = subprocess.run([clang_format, "--style=file",
                                    f"--assume-filename={path}"], input=text, check=True,
                                   capture_output=True, text=True).stdout
        if formatted != text:
            a, b = text.splitlines(), formatted.splitlines()
            line = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            bad.append(f"{rel}:{line + 1}: differs from {os.path.basename(clang_format)}'s "
                       f"formatting (run: {os.path.basename(clang_format)} -i {rel})")
    print(f"check_format: {len(files)} files, {len(bad)} not formatted")
    if bad:
        print("\n".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
