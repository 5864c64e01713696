#!/usr/bin/env python3
"""Holds every include of the library to the module graph of docs/architecture.md.

The graph is the ```layers block of that page: one line per module,
"module: the modules it may include directly". What a module may include is
the closure of that list. A file under src/multiscope/M/ that includes
"multiscope/N/..." with N outside M's closure is a violation, and so is a
folder the graph does not name, or a cycle in the graph itself.

  check_layers.py [--root SRC] [--graph PAGE]   exit 0 clean, 1 on violations
  check_layers.py --self-test                   plants upward includes in a copy
"""
import argparse
import pathlib
import re
import shutil
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r'^\s*#\s*include\s+"multiscope/([A-Za-z0-9_]+)/')
# Generated headers that belong to a module: the protobuf messages are net's.
ALIASES = {"v1": "net"}


def read_graph(page):
    text = pathlib.Path(page).read_text(encoding="utf-8")
    block = re.search(r"```layers\n(.*?)```", text, re.S)
    if not block:
        raise SystemExit(f"{page}: no ```layers block")
    graph = {}
    for n, line in enumerate(block.group(1).splitlines(), 1):
        line = line.split("#")[0].strip()
        if not line:
            continue
        name, _, deps = line.partition(":")
        graph[name.strip()] = deps.split()
    for m, deps in graph.items():
        for d in deps:
            if d not in graph:
                raise SystemExit(f"{page}: layers: {m} names an unknown module {d}")
    return graph


def closure(graph):
    """Each module's allowed includes; a cycle is an error naming its path."""
    done, out = set(), {}

    def visit(m, path):
        if m in path:
            raise SystemExit("layers: cycle " + " -> ".join(path[path.index(m):] + [m]))
        if m in done:
            return out[m]
        allowed = set()
        for d in graph[m]:
            allowed |= {d} | visit(d, path + [m])
        done.add(m)
        out[m] = allowed
        return allowed

    for m in graph:
        visit(m, [])
    return out


def violations(root, graph):
    allowed = closure(graph)
    found = []
    for folder in sorted(p for p in pathlib.Path(root).iterdir() if p.is_dir()):
        m = folder.name
        if m not in graph:
            found.append(f"{folder}: module '{m}' is not in the layers graph")
            continue
        for f in sorted(folder.rglob("*")):
            if f.suffix not in (".h", ".cpp"):
                continue
            for n, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
                hit = INCLUDE.match(line)
                if not hit:
                    continue
                target = ALIASES.get(hit.group(1), hit.group(1))
                if target != m and target not in allowed[m]:
                    found.append(f"{f}:{n}: {m} may not include {target} ({line.strip()})")
    return found


def check(root, page):
    found = violations(root, read_graph(page))
    for v in found:
        print(v)
    print(f"layers: {len(found)} violation(s) in {root}")
    return 1 if found else 0


def self_test(root, page):
    """Plants one wrong include per case in a copy of the tree; each must be caught."""
    cases = [("camera/frame_source.h", "sim", "multiscope/sim/microscope.h"),
             ("match/ncc_search.cpp", "rig", "multiscope/rig/rig_config.h"),
             ("stage/stage.h", "rig", "multiscope/rig/rig_config.h"),
             ("nodes/vision_node.cpp", "sim", "multiscope/sim/microscope.h")]
    graph = read_graph(page)
    if violations(root, graph):
        print("self-test: the tree itself has violations; run the plain check")
        return 1
    failed = 0
    for rel, target, header in cases:
        with tempfile.TemporaryDirectory() as tmp:
            copy = pathlib.Path(tmp) / "multiscope"
            shutil.copytree(root, copy)
            f = copy / rel
            f.write_text(f.read_text(encoding="utf-8") + f'\n#include "{header}"\n', encoding="utf-8")
            found = violations(copy, graph)
            module = rel.split("/")[0]
            ok = len(found) == 1 and f"{module} may not include {target}" in found[0] and rel in found[0]
            print(f"self-test: {rel} including {header}: {'caught' if ok else 'NOT caught'}")
            failed += not ok
    return 1 if failed else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", default=str(HERE / "src" / "multiscope"))
    ap.add_argument("--graph", default=str(HERE / "docs" / "architecture.md"))
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    sys.exit(self_test(a.root, a.graph) if a.self_test else check(a.root, a.graph))


if __name__ == "__main__":
    main()
