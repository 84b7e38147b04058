#!/usr/bin/env python3
"""Import cycles between source files: each `use` (and each `path::item` written in
code) of a crate module is an edge from this file to the file defining that module (`pub use`
re-exports, a module's facade, are not); prints every cycle found (strongly connected components
of more than one file). Exit 1 when there is one.

    scripts/import_cycles.py
"""
import os, re, sys

SRC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")

def module_files():
    """module path (tuple, e.g. ('crate','app','labels')) -> file, for the lib and the bin."""
    mods = {}
    for dirpath, _, files in os.walk(SRC):
        for f in files:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, f), SRC)
            parts = rel[:-3].split(os.sep)
            if parts[-1] == "mod":
                parts = parts[:-1]
            if parts in (["lib"], ["main"]):
                parts = []
            crate = "bin" if parts and parts[0] in ("app", "cli") else "crate"
            mods[(crate,) + tuple(parts)] = os.path.join(dirpath, f)
    return mods

MODS = module_files()
FILE_MOD = {v: k for k, v in MODS.items()}

def resolve(cur, path):
    """The file a path like super::x::Y, crate::a::b, trafficscope::a refers to."""
    parts = path.split("::")
    base = list(cur)
    if parts[0] == "crate":
        base = [cur[0]]
        parts = parts[1:]
    elif parts[0] == "trafficscope":
        base = ["crate"]
        parts = parts[1:]
    elif parts[0] == "super":
        while parts and parts[0] == "super":
            base = base[:-1]
            parts = parts[1:]
    elif parts[0] == "self":
        parts = parts[1:]
    elif tuple(base + parts[:1]) not in MODS:
        return None
    best = None
    for k in range(len(parts) + 1):
        key = tuple(base + parts[:k])
        if key in MODS:
            best = MODS[key]
    return best

def test_start(lines):
    """The line where a file's inline test module starts: a `#[cfg(test)]` followed by `mod x {`.
    A `#[cfg(test)]` before a declaration (`mod tests;`, a `use`, a function) ends nothing."""
    for i, l in enumerate(lines):
        if l.startswith("#[cfg(test)]"):
            nxt = next((m.strip() for m in lines[i + 1 :] if m.strip() and not m.strip().startswith("#[")), "")
            if re.match(r"(pub(\([a-z]+\))? )?mod [a-z_0-9]+\s*\{", nxt):
                return i
    return len(lines)

edges = {}
path_re = re.compile(r"(?<![A-Za-z0-9_:])([a-z_][a-z0-9_]*(?:::[A-Za-z_][A-Za-z0-9_]*)+)")
for f, m in FILE_MOD.items():
    if "/tests/" in f:
        continue
    lines = open(f, encoding="utf-8").read().split("\n")
    # `pub use` re-exports of a module's own children (a facade) are not imports of them.
    text = "\n".join(
        l
        for l in lines[: test_start(lines)]
        if not l.strip().startswith("//") and not re.match(r"\s*pub(\([a-z]+\))? use ", l)
    )
    # expand `use a::{b, c::d}` one level
    for u in re.finditer(r"use\s+([A-Za-z_:]+)::\{([^}]*)\}", text):
        for item in u.group(2).split(","):
            item = item.strip().split(" as ")[0]
            if item:
                text += f"\n{u.group(1)}::{item}"
    # a file's own module is `self`; the parent's module file holds `mod` lines, not imports
    cur = list(m)
    for p in path_re.findall(text):
        t = resolve(cur, p)
        if t and t != f:
            edges.setdefault(f, set()).add(t)

# Tarjan
index, low, stack, on, sccs, n = {}, {}, [], set(), [], [0]
sys.setrecursionlimit(10000)
def visit(v):
    index[v] = low[v] = n[0]; n[0] += 1; stack.append(v); on.add(v)
    for w in edges.get(v, ()):
        if w not in index:
            visit(w); low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop(); on.discard(w); comp.append(w)
            if w == v:
                break
        if len(comp) > 1:
            sccs.append(comp)
for v in list(FILE_MOD):
    if v not in index:
        visit(v)
for c in sccs:
    print("cycle:", " ".join(sorted(os.path.relpath(x, os.path.join(SRC, "..")) for x in c)))
sys.exit(1 if sccs else 0)
