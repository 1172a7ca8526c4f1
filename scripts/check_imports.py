#!/usr/bin/env python3
"""Import cycles in the library crate: reads every `crate::`, `super::` and `self::` path of
every file under SRC (use lines, grouped uses and inline paths such as
`crate::config::SimConfig`; comments, strings and `#[cfg(test)]` modules left out), maps
each to the file that defines it, and reports every cycle between files and between
top-level modules (folders and the files directly under src/).

    python3 scripts/check_imports.py [SRC]      # default: src; exit 1 on a cycle
    python3 scripts/check_imports.py --self-test  # the fixtures: a planted cycle is found

The binary's files (src/main.rs, src/cli/) are a crate of their own and are left out.
"""
import os
import re
import sys

BINARY = ("main.rs", "cli")
IDENT = r"[A-Za-z_][A-Za-z0-9_]*"


def module_files(src):
    """{module path tuple: file} for every .rs file of the library under src."""
    mods = {}
    for root, dirs, files in os.walk(src):
        rel_root = os.path.relpath(root, src)
        parts = [] if rel_root == "." else rel_root.split(os.sep)
        if parts and parts[0] in BINARY:
            continue
        for f in files:
            if not f.endswith(".rs") or (not parts and f in BINARY):
                continue
            name = f[:-3]
            if not parts and name == "lib":
                path = ()
            elif name == "mod":
                path = tuple(parts)
            else:
                path = tuple(parts + [name])
            mods[path] = os.path.join(root, f)
    return mods


def strip_code(text):
    """`text` without comments, string and char literals, and `#[cfg(test)]` modules."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif c == '"' or (c == "r" and re.match(r'r#*"', text[i:])):
            m = re.match(r'r(#*)"', text[i:])
            if m:
                end = '"' + m.group(1)
                j = text.find(end, i + len(m.group(0)))
                i = n if j < 0 else j + len(end)
            else:
                j = i + 1
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                i = j + 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.|[^\\'])'", text[i:]):
            i += len(re.match(r"'(\\.|[^\\'])'", text[i:]).group(0))
        else:
            out.append(c)
            i += 1
    code = "".join(out)
    # #[cfg(test)] mod NAME { ... } removed by brace matching.
    while True:
        m = re.search(r"#\[cfg\(test\)\]\s*(pub\s+)?mod\s+" + IDENT + r"\s*\{", code)
        if not m:
            return code
        depth, j = 1, m.end()
        while j < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[j], 0)
            j += 1
        code = code[: m.start()] + code[j:]


def path_trees(code, children=()):
    """Every path that starts with crate::, super::, self:: or the name of one of the
    module's own submodules (`children`: `profile::load`, `use profile::X` in robot/),
    grouped uses expanded: a list of segment lists (`super` kept as a segment)."""
    paths = []
    heads = ["crate", "super", "self"] + sorted(children)
    for m in re.finditer(r"(?<![A-Za-z0-9_:])(" + "|".join(heads) + r")\s*::", code):
        head = [m.group(1)] if m.group(1) in ("crate", "super", "self") else ["self", m.group(1)]
        i = m.end()
        # super::super::…
        while True:
            s = re.match(r"\s*(super)\s*::", code[i:])
            if not s:
                break
            head.append("super")
            i += s.end()
        paths.extend(head + p for p in parse_tree(code, i)[0])
    return paths


def parse_tree(code, i):
    """The paths of a use tree at `code[i:]`: `a::b`, `a::{b, c::d}`, `*`; and the end."""
    m = re.match(r"\s*(\{|\*|" + IDENT + ")", code[i:])
    if not m:
        return [[]], i
    tok = m.group(1)
    i += m.end()
    if tok == "*":
        return [[]], i
    if tok == "{":
        paths = []
        while True:
            sub, i = parse_tree(code, i)
            paths.extend(sub)
            m = re.match(r"\s*(as\s+" + IDENT + r"\s*)?([,}])", code[i:])
            if not m:
                return paths, i
            i += m.end()
            if m.group(2) == "}":
                return paths, i
            if re.match(r"\s*\}", code[i:]):
                i += re.match(r"\s*\}", code[i:]).end()
                return paths, i
    m2 = re.match(r"\s*::", code[i:])
    if m2:
        sub, i = parse_tree(code, i + m2.end())
        return [[tok] + p for p in sub], i
    return [[tok]], i


def resolve(segments, here, mods):
    """The module (path tuple) a path names: its longest prefix that is a module."""
    base = list(here)
    rest = list(segments)
    if rest and rest[0] == "crate":
        base, rest = [], rest[1:]
    elif rest and rest[0] == "self":
        rest = rest[1:]
    while rest and rest[0] == "super":
        base = base[:-1]
        rest = rest[1:]
    full = base + [s for s in rest if s != "self"]
    for k in range(len(full), -1, -1):
        if tuple(full[:k]) in mods:
            return tuple(full[:k])
    return ()


def edges_of(src):
    mods = module_files(src)
    edges = {}
    for path, file in mods.items():
        code = strip_code(open(file, encoding="utf-8").read())
        # A mod.rs's own paths are relative to its module; a file's `super` is its parent.
        children = {m[-1] for m in mods if len(m) == len(path) + 1 and m[: len(path)] == path}
        targets = set()
        for p in path_trees(code, children):
            t = resolve(p, path, mods)
            if t != path and t != ():
                targets.add(t)
        edges[path] = targets
    return mods, edges


def sccs(graph):
    """Tarjan's strongly connected components with more than one node."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]
    sys.setrecursionlimit(10000)

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def one_cycle(comp, graph):
    """A shortest cycle through the component's first node (breadth-first)."""
    start = comp[0]
    members = set(comp)
    prev = {start: None}
    queue = [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(graph.get(v, ())):
            if w not in members:
                continue
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                return list(reversed(path)) + [start]
            if w not in prev:
                prev[w] = v
                queue.append(w)
    return comp


def check(src, quiet=False):
    """The cycles found under src as printable lines (empty: none)."""
    mods, edges = edges_of(src)
    name = lambda p: os.path.relpath(mods[p], src)
    problems = []
    for comp in sccs(edges):
        cyc = one_cycle(comp, edges)
        problems.append(
            f"file cycle ({len(comp)} files): " + " -> ".join(name(p) for p in cyc)
            + ("" if len(comp) == len(cyc) - 1 else f"; all: {', '.join(name(p) for p in comp)}")
        )
    top = {}
    for a, ts in edges.items():
        if not a:
            continue
        for b in ts:
            if b and b[0] != a[0]:
                top.setdefault(a[0], set()).add(b[0])
    for comp in sccs(top):
        cyc = one_cycle(comp, top)
        why = []
        for x, y in zip(cyc, cyc[1:]):
            via = sorted(
                f"{name(a)} -> {name(b)}"
                for a, ts in edges.items()
                for b in ts
                if a and b and a[0] == x and b[0] == y
            )
            why.append(f"{x} -> {y} ({via[0]}{'' if len(via) == 1 else f' and {len(via) - 1} more'})")
        problems.append(
            f"module cycle ({len(comp)} modules: {', '.join(comp)}), for one: " + "; ".join(why)
        )
    return problems


def self_test():
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fixtures", "imports")
    bad = check(os.path.join(here, "cycle", "src"))
    good = check(os.path.join(here, "acyclic", "src"))
    ok = (
        any(p.startswith("file cycle") and "a.rs" in p and "b/mod.rs" in p for p in bad)
        and any(p.startswith("module cycle") for p in bad)
        and any("c.rs" in p and "b/inner.rs" in p for p in bad)
        and not good
    )
    for p in bad:
        print(f"  planted: {p}")
    print("check_imports self-test:", "ok" if ok else f"FAILED (acyclic fixture: {good})")
    return 0 if ok else 1


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    src = sys.argv[1] if len(sys.argv) > 1 else "src"
    problems = check(src)
    for p in problems:
        print(p)
    if problems:
        print(f"check_imports: {len(problems)} cycle(s) in {src}")
        return 1
    print(f"check_imports: no import cycle between files or top-level modules in {src}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
