#!/usr/bin/env python3
"""Public headers pull in neither toml++ nor hdf5.h.

Every header under include/sabat/ except the internal ones below is
preprocessed alone (c++ -M -MG: the full list of what it includes,
transitively; headers that are not found are listed by name) and fails when
that list holds toml++ or hdf5.h. The internal headers are the library's
own readers and writers (TOML and HDF5 layers) and are used by its sources
and tests only.

usage: check_public_headers.py CXX SOURCE_DIR GENERATED_DIR
"""
import pathlib
import subprocess
import sys

INTERNAL = {
    "sabat/io/toml_reader.hpp",   # the strict TOML reader (toml++)
    "sabat/io/hdf5.hpp",          # the HDF5 layer (hdf5.h)
    "sabat/flight/config_toml.hpp",  # flight keys from a parsed TOML table
    "sabat/io/key_table.hpp",     # key-table rows read from a parsed TOML table
    "sabat/ensemble/keys.hpp",    # the ensemble file's key table (its reader)
    "sabat/window/keys.hpp",      # the window file's key table (its reader)
}
FORBIDDEN = ("toml++", "hdf5.h", "H5public.h")


def main():
    cxx, source, generated = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
    include = source / "include"
    headers = sorted(p.relative_to(include).as_posix() for p in include.rglob("*.hpp"))
    bad, checked = [], 0
    for h in headers:
        if h in INTERNAL:
            continue
        out = subprocess.run(
            [cxx, "-std=c++20", "-M", "-MG", "-I", str(include), "-I", generated, "-x", "c++",
             str(include / h)],
            capture_output=True, text=True)
        if out.returncode != 0:
            bad.append(f"{h}: preprocessing failed: {out.stderr.strip()[:300]}")
            continue
        checked += 1
        deps = out.stdout.replace("\\\n", " ").split()
        hits = sorted({d for d in deps if any(f in d for f in FORBIDDEN)})
        if hits:
            bad.append(f"{h} pulls in {', '.join(hits)}")
    if checked < 30:
        bad.append(f"only {checked} public headers checked: the include folder was not found?")
    for b in bad:
        print(b)
    print(f"{checked} public headers checked, {len(bad)} problem(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
