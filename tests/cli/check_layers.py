#!/usr/bin/env python3
"""The build enforces the layers of docs/architecture.md.

The table "Layers" of docs/architecture.md names each area's library and the
libraries it links ("all": every layer above it in the table). With the
compile command of one source of each area (the build's
compile_commands.json: the include path CMake gives that library):
  - one header of every area the library does not see (not linked, directly
    or through what it links: a higher layer or a sibling) is included alone
    and must be "No such file";
  - every area it does see has its folder <build>/layers/<area> on the path;
  - every header of the area itself is preprocessed, so that a header that
    includes upward fails even when no source of its area includes it.
So an upward include fails to build, and the table, the CMake libraries and
the include paths agree.

usage: check_layers.py SOURCE_DIR BUILD_DIR
"""
import json
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

ROW = re.compile(r"^\|\s*(\d+)\s*\|\s*`([a-z_]+)`\s*\|([^|]*)\|")


def layer_table(source):
    """{area: [linked areas]} from the table of docs/architecture.md."""
    links = {}
    text = (source / "docs/architecture.md").read_text()
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    for line in section.splitlines():
        m = ROW.match(line)
        if m:
            cell = m.group(3).strip()
            # "all ...": every layer above in the table
            links[m.group(2)] = list(links) if cell.startswith("all") else \
                re.findall(r"`([a-z_]+)`", cell)
    return links


def closure(area, links):
    seen, todo = {area}, [area]
    while todo:
        for b in links.get(todo.pop(), []):
            if b not in seen:
                seen.add(b)
                todo.append(b)
    return seen


def probe_header(source, area):
    """One header of the area, as it is included ("sabat/<area>/x.hpp")."""
    if area == "api":
        return "sabat/sabat.hpp"
    folder = source / "include/sabat" / area
    headers = sorted(folder.glob("*.hpp")) if folder.is_dir() else []
    return f"sabat/{area}/{headers[0].name}" if headers else None


def flags_of(entry):
    """The compile command of one source without its source, output and dependency flags."""
    args = entry["arguments"] if "arguments" in entry else shlex.split(entry["command"])
    if pathlib.Path(args[0]).name == "ccache":
        args = args[1:]
    out, skip = [args[0]], False
    for a in args[1:]:
        if skip:
            skip = False
            continue
        if a in ("-o", "-MF", "-MT", "-MQ"):
            skip = True
            continue
        if a in ("-c", "-MD", "-MMD") or a == entry["file"] or a.endswith(entry["file"]):
            continue
        out.append(a)
    return out


def main():
    source, build = pathlib.Path(sys.argv[1]).resolve(), pathlib.Path(sys.argv[2]).resolve()
    links = layer_table(source)
    problems = []
    if len(links) < 10:
        problems.append(f"only {len(links)} layers in docs/architecture.md's table")
    for area, deps in links.items():
        for d in deps:
            if d not in links:
                problems.append(f"{area} links {d}, which is not a layer of the table")
    for folder in sorted((source / "include/sabat").iterdir()):
        if folder.is_dir() and folder.name not in links:
            problems.append(f"include/sabat/{folder.name}/ is no layer of docs/architecture.md's "
                            "table (a new area: a sabat_layer line in CMakeLists.txt and a row)")
    commands = json.loads((build / "compile_commands.json").read_text())
    # one compile command per area: a source of src/<area>/ (cli: the commands)
    by_area = {}
    for e in commands:
        rel = pathlib.Path(e["file"]).resolve().relative_to(source) \
            if pathlib.Path(e["file"]).resolve().is_relative_to(source) else None
        if rel is None or rel.parts[0] != "src" or len(rel.parts) < 3:
            continue
        area = rel.parts[1]
        if area in links and area not in by_area and rel.name != "mpi_runner.cpp":
            by_area[area] = e
    for area in links:
        if area not in by_area:
            problems.append(f"{area}: no source of src/{area}/ in {build}/compile_commands.json")
    probes = {a: probe_header(source, a) for a in links}
    jobs = []
    with tempfile.TemporaryDirectory() as tmp:
        for area, entry in sorted(by_area.items()):
            visible = closure(area, links)
            flags = flags_of(entry)
            # every header of the area itself, with the area's own include
            # path: a header that includes upward fails here even when no
            # source of its area includes it
            own = ["sabat/sabat.hpp"] if area == "api" else [
                f"sabat/{area}/{h.name}"
                for h in sorted((source / "include/sabat" / area).glob("*.hpp"))]
            for i, header in enumerate(own):
                probe = pathlib.Path(tmp) / f"{area}-own-{i}.cpp"
                probe.write_text(f'#include "{header}"\n')
                jobs.append((area, area, header, True,
                             flags + ["-E", "-o", "/dev/null", str(probe)], entry["directory"]))
            roots = {pathlib.Path(f[2:]).resolve() for f in flags if f.startswith("-I")}
            roots |= {pathlib.Path(flags[i + 1]).resolve() for i, f in enumerate(flags[:-1])
                      if f == "-isystem"}
            for other, header in sorted(probes.items()):
                if header is None:
                    continue
                if other in visible:
                    # allowed: its folder of the build is on the include path (its
                    # headers preprocess there: the own-header probes of `other`,
                    # and of `area`, which include them)
                    if (build / "layers" / other) not in roots:
                        problems.append(f"{area} links {other}, but {build}/layers/{other} is "
                                        "not on its include path")
                    continue
                probe = pathlib.Path(tmp) / f"{area}-{other}.cpp"
                probe.write_text(f'#include "{header}"\n')
                jobs.append((area, other, header, other in visible,
                             flags + ["-E", "-o", "/dev/null", str(probe)], entry["directory"]))

        def run(job):
            area, other, header, allowed, cmd, cwd = job
            r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
            if allowed and r.returncode != 0:
                return f"{area} sees {other}, but {header} does not preprocess with {area}'s " \
                       f"include path: {r.stderr[:300]}"
            if not allowed:
                if r.returncode == 0:
                    return f"{area} does not link {other}, yet {header} is on its include path"
                if "No such file" not in r.stderr and "not found" not in r.stderr:
                    return f"{area}: {header} failed for another reason: {r.stderr[:300]}"
            return None

        with ThreadPoolExecutor(max_workers=2) as pool:
            results = list(pool.map(run, jobs))
    problems += [r for r in results if r]
    allowed = sum(1 for j in jobs if j[3])
    for p in problems:
        print(p)
    print(f"{len(by_area)} area libraries, {len(jobs)} includes probed "
          f"({allowed} allowed, {len(jobs) - allowed} refused), {len(problems)} problem(s)")
    return 1 if problems or len(jobs) < 100 else 0


if __name__ == "__main__":
    sys.exit(main())
