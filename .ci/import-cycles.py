#!/usr/bin/env python3
"""Fails when two files of src/ import each other, directly or round a longer loop.

Each `use` path and each inline `crate::`/`super::`/`self::` path is resolved to the file that
defines the item it names (following `pub use` re-exports), so a module's facade re-exports do
not hide the real edge. An edge from a file to itself, or from a parent to the child module it
declares (`mod x;`), is not an import. Run by `.ci/run`; `--graph` prints every edge.
"""
import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")

def module_files():
    """Maps a module path (tuple of names, () for the crate root) to its file."""
    mods = {}
    for dirpath, _dirs, files in os.walk(ROOT):
        for f in files:
            if not f.endswith(".rs"):
                continue
            rel = os.path.relpath(os.path.join(dirpath, f), ROOT)
            parts = rel[:-3].split(os.sep)
            if parts in (["lib"],):
                key = ()
            elif parts == ["main"]:
                continue  # the binary is its own crate
            elif parts[-1] == "mod":
                key = tuple(parts[:-1])
            else:
                key = tuple(parts)
            mods[key] = rel
    return mods

COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
STRING = re.compile(r'"(?:\\.|[^"\\])*"')
USE = re.compile(r"\b(pub(?:\([^)]*\))?\s+)?use\s+([^;]+);", re.S)
INLINE = re.compile(r"\b((?:crate|super|self)(?:\s*::\s*[A-Za-z_][A-Za-z0-9_]*)+)")
ITEM = re.compile(
    r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:unsafe\s+|const\s+|async\s+|extern\s+\"C\"\s+)*"
    r"(?:struct|enum|fn|trait|type|const|static|union|macro_rules!)\s+([A-Za-z_][A-Za-z0-9_]*)",
    re.M,
)

def expand(tree):
    """Expands a use tree (`a::{b, c::{d as e}, *}`) into paths (lists of names)."""
    tree = re.sub(r"\s+", "", tree)
    out = []

    def walk(prefix, s):
        # split s at top-level commas
        depth, start, parts = 0, 0, []
        for i, ch in enumerate(s):
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            elif ch == "," and depth == 0:
                parts.append(s[start:i])
                start = i + 1
        parts.append(s[start:])
        for p in parts:
            if not p:
                continue
            if "{" in p:
                head, rest = p.split("{", 1)
                head = [x for x in head.split("::") if x]
                walk(prefix + head, rest[:-1])
            else:
                p = p.split("as")[0] if re.search(r"[a-z_0-9]as[A-Za-z_]", p) is None and "as" in p and p.endswith("as") else p
                p = re.split(r"(?<=[A-Za-z0-9_*])as(?=[A-Za-z_])", p)[0] if " as " in p else p
                out.append(prefix + [x for x in p.split("::") if x])

    walk([], tree)
    return out

def expand_use(text):
    """Like expand, but keeps `as` aliases readable (they are stripped before joining)."""
    text = re.sub(r"\bas\s+[A-Za-z_][A-Za-z0-9_]*", "", text)
    return expand(text)

def main():
    mods = module_files()
    sources = {}
    for key, rel in mods.items():
        with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
            text = f.read()
        text = COMMENT.sub("", text)
        text = STRING.sub('""', text)
        sources[key] = text
    items = {key: set(ITEM.findall(text)) for key, text in sources.items()}
    reexports = {}
    uses = {}
    for key, text in sources.items():
        reexports[key] = {}
        uses[key] = []
        for m in USE.finditer(text):
            for path in expand_use(m.group(2)):
                uses[key].append(path)
                if m.group(1) and path and path[-1] != "*":
                    reexports[key][path[-1]] = path
                elif m.group(1) and path and path[-1] == "*":
                    reexports[key].setdefault("*", []).append(path[:-1])
        for m in INLINE.finditer(text):
            uses[key].append(re.sub(r"\s+", "", m.group(1)).split("::"))

    def absolute(base, path):
        """Makes a path absolute from the module `base` it is written in."""
        if not path:
            return None
        head = path[0]
        if head == "crate":
            return list(path[1:])
        if head == "self":
            return list(base) + list(path[1:])
        if head == "super":
            b = list(base)
            i = 0
            while i < len(path) and path[i] == "super":
                if not b:
                    return None
                b.pop()
                i += 1
            return b + list(path[i:])
        # a path relative to the current module (a child module), else an external crate
        if tuple(list(base) + [head]) in mods:
            return list(base) + list(path)
        return None

    def resolve(path, depth=0):
        """Returns the module that defines what the absolute `path` names."""
        if path is None or depth > 20:
            return None
        mod = ()
        i = 0
        while i < len(path) and tuple(list(mod) + [path[i]]) in mods:
            mod = tuple(list(mod) + [path[i]])
            i += 1
        if i == len(path):
            return mod
        name = path[i]
        if name == "*" or name in items.get(mod, ()):
            return mod
        if name in reexports.get(mod, {}):
            target = absolute(mod, reexports[mod][name])
            if target is not None:
                return resolve(target + path[i + 1:], depth + 1)
        for glob in reexports.get(mod, {}).get("*", []):
            target = absolute(mod, glob)
            if target is not None:
                r = resolve(target + [name], depth + 1)
                if r is not None and name in items.get(r, ()):
                    return r
        return mod

    edges = {key: set() for key in mods}
    for key, paths in uses.items():
        for path in paths:
            target = resolve(absolute(key, path))
            if target is None or target == key:
                continue
            # a parent re-exporting its child's items is the child's facade, not an import
            if target[: len(key)] == key and key in reexports and any(
                absolute(key, p) and resolve(absolute(key, p)) == target
                for p in reexports[key].values() if isinstance(p, list) and p and isinstance(p[0], str)
            ) and path in reexports[key].values():
                continue
            edges[key].add(target)

    if "--graph" in sys.argv:
        for key in sorted(edges, key=lambda k: mods[k]):
            for t in sorted(edges[key], key=lambda k: mods[k]):
                print(f"{mods[key]} -> {mods[t]}")

    # Tarjan's strongly connected components
    index, low, on, stack, sccs, counter = {}, {}, set(), [], [], [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                strong(w)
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
            if len(comp) > 1:
                sccs.append(comp)

    sys.setrecursionlimit(10000)
    for v in list(edges):
        if v not in index:
            strong(v)
    if not sccs:
        print(f"import cycles: none among {len(mods)} files")
        return 0
    for comp in sccs:
        names = sorted(mods[k] for k in comp)
        print("import cycle among: " + ", ".join(names))
        for a in comp:
            for b in sorted(edges[a] & set(comp), key=lambda k: mods[k]):
                print(f"    {mods[a]} -> {mods[b]}")
    print(f"{len(sccs)} import cycle(s)")
    return 1

if __name__ == "__main__":
    sys.exit(main())
