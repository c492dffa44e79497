#!/usr/bin/env python3
"""The folder-to-folder #include graph of lib/src and lib/include/pbvo, checked against the floors.

Every file belongs to a folder: lib/src/F/... to F, lib/include/pbvo/F/... to F (the public
headers mirror the source folders). An include of another folder's file is an edge. The library
stands on floors (docs/architecture.md); a folder may include its own files and those of the
floors below it, never one beside or above it:

    render
    scene
    field
    index
    points   volume
    core

  scripts/check_layers.py [ROOT]

prints every edge with its count, then each edge that breaks the floors (a pair included both
ways first), and exits 1 if there is one.
"""
import collections
import os
import re
import sys

# Each folder and the folders it may include.
FLOORS = {
    "core": set(),
    "points": {"core"},
    "volume": {"core"},
    "index": {"core", "points"},
    "field": {"core", "points", "volume", "index"},
    "scene": {"core", "points", "volume", "index", "field"},
    "render": {"core", "points", "volume", "index", "field", "scene"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)


def folder_of(include, stems):
    """The folder of an included path ("pbvo/F/x.hpp" or the private "F/x.hpp"), or None. A flat
    public header "pbvo/x.hpp" (the layout before the headers mirrored the folders) belongs to the
    folder of its same-named .cpp."""
    parts = include.split("/")
    if parts[0] == "pbvo":
        parts = parts[1:]
        if len(parts) == 1:
            return stems.get(os.path.splitext(parts[0])[0])
    return parts[0] if len(parts) == 2 and parts[0] in FLOORS else None


def source_stems(root):
    stems = {}
    for d, _, files in os.walk(os.path.join(root, "lib/src")):
        for f in files:
            if f.endswith(".cpp"):
                stems.setdefault(os.path.splitext(f)[0], os.path.basename(d))
    return stems


def edges(root):
    stems = source_stems(root)
    found = collections.defaultdict(list)  # (from, to) -> [file]
    for base in ("lib/src", "lib/include/pbvo"):
        for d, _, files in os.walk(os.path.join(root, base)):
            sub = os.path.relpath(d, os.path.join(root, base))
            for f in files:
                me = sub.split(os.sep)[0] if sub != "." else stems.get(os.path.splitext(f)[0])
                if me not in FLOORS:
                    continue
                path = os.path.join(d, f)
                with open(path, errors="replace") as text:
                    for inc in INCLUDE.findall(text.read()):
                        to = folder_of(inc, stems)
                        if to and to != me:
                            found[(me, to)].append(f"{os.path.relpath(path, root)} -> {inc}")
    return found


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(
        os.path.dirname(os.path.abspath(__file__)))
    found = edges(root)
    for (a, b), where in sorted(found.items()):
        print(f"{a} -> {b}: {len(where)}")
    both = sorted((a, b) for (a, b) in found if a < b and (b, a) in found)
    wrong = sorted(e for e in found if e[1] not in FLOORS[e[0]])
    for a, b in both:
        print(f"included both ways: {a} <-> {b} ({found[(a, b)][0]}; {found[(b, a)][0]})")
    for a, b in wrong:
        print(f"against the floors: {a} -> {b}, e.g. {found[(a, b)][0]}")
    print(f"{len(both)} folder pairs included both ways, {len(wrong)} edges against the floors")
    return 1 if both or wrong else 0


if __name__ == "__main__":
    sys.exit(main())
