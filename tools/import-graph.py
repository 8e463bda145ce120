#!/usr/bin/env python3
"""The import graph of a crate's files, from its `use` lines and paths: its levels, its circles and
the imports that close them.

    tools/import-graph.py crates/nullscope-core/src      # the core
    tools/import-graph.py src --skip bench.rs             # the app and the command line
    tools/import-graph.py crates/nullscope-core/src --check   # exit 1 on a circle or an import back up
    tools/import-graph.py crates/nullscope-core/src --check --layers numerics,media,walk,services
                                                          # and on a folder naming one after it

A file is a node (`methods/delta.rs` is `methods::delta`; `mod.rs` and `lib.rs` are their folder's
module). An edge runs from a file to each file whose items it names through `crate::…`,
`super::…` or `self::…` paths, in `use` lines or inline; `mod x;` declarations are not edges (a
parent declares its children; it imports them only where it names their items). Test modules
(`#[cfg(test)]` to the end of the file) and comments are left out. A circle is a strongly
connected set of more than one file; the level of a file is the length of the longest chain of
imports below it, once each circle is taken as one node.
"""

import argparse
import os
import re
import sys


def module_of(root, path):
    """`methods/delta.rs` -> ('methods', 'delta'); `methods/mod.rs` -> ('methods',)."""
    rel = os.path.relpath(path, root)[:-3].split(os.sep)
    if rel[-1] in ("mod", "lib", "main"):
        rel = rel[:-1]
    return tuple(rel)


def code_of(text):
    """The file's code: no comments, no strings' or chars' contents, no test module."""
    cut = re.search(r"^\s*#\[cfg\(test\)\]\s*\n\s*(pub(\(\w+\))?\s+)?mod\s+\w+\s*\{", text, re.M)
    if cut:
        text = text[: cut.start()]
    out, i, n = [], 0, len(text)
    while i < n:
        ch = text[i]
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                i += 1
        elif text.startswith("/*", i):
            depth = 0
            while i < n:
                if text.startswith("/*", i):
                    depth, i = depth + 1, i + 2
                elif text.startswith("*/", i):
                    depth, i = depth - 1, i + 2
                    if depth == 0:
                        break
                else:
                    i += 1
        elif ch == "r" and re.match(r'r#*"', text[i:]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r"r(#*)", text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            out.append('""')
            i = n if end < 0 else end + 1 + len(hashes)
        elif ch == '"':
            i += 1
            while i < n and text[i] != '"':
                i += 2 if text[i] == "\\" else 1
            out.append('""')
            i += 1
        elif ch == "'" and re.match(r"'(\\.[^']*|[^'\\])'", text[i:]):
            i += re.match(r"'(\\.[^']*|[^'\\])'", text[i:]).end()
            out.append("' '")
        else:
            out.append(ch)
            i += 1
    return "".join(out)


def paths_in(code, children):
    """Every path that starts with crate, super or self, or with the name of a child module
    (`status_bar::StatusBar` in a mod.rs), with `use` groups expanded; a child's path is given
    as `self::…`."""
    found = []
    for match in re.finditer(r"\buse\s+([^;]+);", code):
        found.extend(expand(match.group(1).replace("\n", " ").replace(" ", "")))
    body = re.sub(r"\buse\s+[^;]+;", "", code)
    found.extend(re.findall(r"\b((?:crate|super|self)(?:::\w+)+)", body))
    if children:
        child = "|".join(sorted(children))
        found.extend(
            "self::" + path
            for path in re.findall(r"(?<![:\w])((?:%s)(?:::\w+)+)" % child, body)
        )
    found = [
        "self::" + path if path.split("::")[0] in children else path for path in found
    ]
    return found


def expand(tree):
    """`a::{b, c::{d}}` -> ['a::b', 'a::c::d'] (top-level braces only matter here)."""
    brace = tree.find("{")
    if brace < 0:
        return [tree]
    prefix, inner = tree[:brace], tree[brace + 1 : tree.rfind("}")]
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(inner):
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(inner[start:i])
            start = i + 1
    parts.append(inner[start:])
    out = []
    for part in parts:
        if part:
            out.extend(expand(prefix + part))
    return out


def super_base(here, count):
    """The module `count` levels of `super` above `here` (a file's `self` is the file itself, and
    a mod.rs's is its folder, which is the same node here)."""
    base = here
    for _ in range(count):
        base = base[:-1]
    return base


def graph(root, skip):
    files = []
    for folder, _, names in os.walk(root):
        for name in names:
            if name.endswith(".rs") and name not in skip:
                files.append(os.path.join(folder, name))
    modules = {}
    is_dir_module = {}
    for path in files:
        module = module_of(root, path)
        modules[module] = path
        is_dir_module[module] = os.path.basename(path) in ("mod.rs", "lib.rs", "main.rs")
    edges = {module: set() for module in modules}
    for module, path in modules.items():
        code = code_of(open(path, encoding="utf-8").read())
        children = {
            other[-1]
            for other in modules
            if len(other) == len(module) + 1 and other[: len(module)] == module
        }
        for found in paths_in(code, children):
            segments = found.split("::")
            if segments[0] == "crate":
                base, rest = (), segments[1:]
            else:
                rest = segments
                ups = 0
                while rest and rest[0] in ("self", "super"):
                    ups += rest[0] == "super"
                    rest = rest[1:]
                base = super_base(module, ups)
            target = base if base in modules else None
            for i in range(1, len(rest) + 1):
                candidate = base + tuple(rest[:i])
                if candidate in modules:
                    target = candidate
                else:
                    break
            if target is not None and target != module:
                edges[module].add(target)
    return modules, edges


def circles(edges):
    """Tarjan's strongly connected components."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            out.append(component)

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def name(module):
    return "::".join(module) or "(crate root)"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("root")
    parser.add_argument("--skip", action="append", default=[], help="a file name to leave out")
    parser.add_argument("--check", action="store_true", help="exit 1 on any circle or import back up")
    parser.add_argument(
        "--layers",
        help="the top folders in order, lowest first: a file may import from its own folder and "
        "those before it, and a file outside them (the crate root, error.rs) from any",
    )
    args = parser.parse_args()
    modules, edges = graph(args.root, set(args.skip))
    components = circles(edges)
    component_of = {v: i for i, c in enumerate(components) for v in c}
    # Levels over the condensation (Tarjan emits components in reverse topological order).
    level = {}
    for i, component in enumerate(components):
        below = [
            level[component_of[w]]
            for v in component
            for w in edges[v]
            if component_of[w] != i
        ]
        level[i] = 1 + max(below, default=-1)
    by_level = {}
    for v in modules:
        by_level.setdefault(level[component_of[v]], []).append(name(v))
    print(f"{args.root}: {len(modules)} files on {len(by_level)} levels")
    for lvl in sorted(by_level):
        print(f"  level {lvl}: {', '.join(sorted(by_level[lvl]))}")
    loops = [sorted(c) for c in components if len(c) > 1]
    print(f"circles: {len(loops)}")
    for loop in loops:
        members = set(loop)
        print("  " + " ↔ ".join(name(v) for v in loop))
        for v in loop:
            for w in sorted(edges[v]):
                if w in members:
                    print(f"    {name(v)} → {name(w)}")
    # An import back up: a file that names its own folder's module (`mod.rs`, `lib.rs`) or an
    # ancestor's, which declares it. Re-exports in the parent make this easy to write by accident.
    upward = sorted(
        (v, w) for v in modules for w in edges[v] if len(w) < len(v) and v[: len(w)] == w
    )
    print(f"imports back up: {len(upward)}")
    for v, w in upward:
        print(f"    {name(v)} → {name(w)}")
    crossings = []
    if args.layers:
        order = args.layers.split(",")
        rank = {folder: i for i, folder in enumerate(order)}
        for v in sorted(modules):
            for w in sorted(edges[v]):
                if v and w and v[0] in rank and w[0] in rank and rank[w[0]] > rank[v[0]]:
                    crossings.append((v, w))
        print(f"layers {' < '.join(order)}: {len(crossings)} import(s) from a lower layer up")
        for v, w in crossings:
            print(f"    {name(v)} → {name(w)}")
    if args.check and (loops or upward or crossings):
        sys.exit(1)


if __name__ == "__main__":
    main()
