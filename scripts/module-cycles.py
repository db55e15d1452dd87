#!/usr/bin/env python3
"""Import circles between a crate's top-level modules.

A top-level module is `src/NAME.rs` or `src/NAME/` (its submodules belong to it); `lib.rs` is the
root, which declares the modules and re-exports, and is left out. Module A depends on B where A's
files name `crate::B` (in a `use`, a path or a `#[macro_export]` macro that B defines, called as
`crate::m!` or `$crate::m!`), or where one of A's `use crate::{…}` groups names B. Prints each
circle (a strongly connected component of more than one module) and exits 1 if there is one.

    python3 scripts/module-cycles.py [crates/vsao/src]
"""
import pathlib
import re
import sys

src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "crates/vsao/src")
modules = {}
for p in sorted(src.iterdir()):
    if p.name in ("lib.rs", "main.rs", "shaders"):
        continue
    if p.suffix == ".rs":
        modules[p.stem] = [p]
    elif p.is_dir():
        modules[p.name] = sorted(p.rglob("*.rs"))


def strip(text):
    """The code without comments and strings (doc examples name paths that are not imports)."""
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return re.sub(r'"(\\.|[^"\\])*"', '""', text)


code = {m: "\n".join(strip(f.read_text()) for f in files) for m, files in modules.items()}
# Exported macros live at the crate's root; each counts as the module that defines it.
macro_home = {}
for m, text in code.items():
    for name in re.findall(r"#\[macro_export\][^\n]*\n(?:\s*#\[[^\n]*\n)*\s*macro_rules!\s*(\w+)", text):
        macro_home[name] = m

deps = {m: set() for m in modules}
for m, text in code.items():
    for name in re.findall(r"\bcrate::(\w+)", text):
        target = macro_home.get(name, name) if re.search(rf"crate::{name}!", text) else name
        if target in modules and target != m:
            deps[m].add(target)
    for group in re.findall(r"\bcrate::\{([^;]*)\}", text):
        for name in re.findall(r"(?:^|[,{]\s*)(\w+)", group):
            if name in modules and name != m:
                deps[m].add(name)

# Tarjan's strongly connected components.
index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]


def visit(v):
    index[v] = low[v] = counter[0]
    counter[0] += 1
    stack.append(v)
    on.add(v)
    for w in sorted(deps[v]):
        if w not in index:
            visit(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop()
            on.discard(w)
            comp.append(w)
            if w == v:
                break
        comps.append(sorted(comp))


sys.setrecursionlimit(10000)
for v in sorted(modules):
    if v not in index:
        visit(v)
circles = [c for c in comps if len(c) > 1]
for c in circles:
    edges = [f"{a} -> {b}" for a in c for b in sorted(deps[a]) if b in c]
    print(f"circle: {', '.join(c)}\n  " + "\n  ".join(edges))
if "-v" in sys.argv:
    for m in sorted(modules):
        print(f"{m}: {', '.join(sorted(deps[m]))}")
print(f"{len(modules)} top-level modules, {len(circles)} circle(s)")
sys.exit(1 if circles else 0)
