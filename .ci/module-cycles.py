#!/usr/bin/env python3
"""Import circles between the modules of each crate: exit 1 if any.

For every `.rs` file of a crate's `src/` (its module path from the file path), the code before
its first `#[cfg(test)]`, comments stripped, is searched for `crate::a::b::...` paths, including
those inside `use crate::{a::x, b}` groups. Each path names the longest module that exists, and
file A depends on module B when A's code names it. A module and its own ancestors or
descendants are not an import circle (a parent declares its children), so those edges are left
out. A circle is a strongly connected set of two or more modules; each is printed with one
dependency per member, and the script exits 1.

Usage: module-cycles.py CRATE_DIR...
"""

import re
import sys
from pathlib import Path


def module_of(src: Path, file: Path) -> tuple:
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts = parts[:-1]
    return tuple(parts)


def code(text: str) -> str:
    text = text.split("#[cfg(test)]", 1)[0]
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    return "\n".join(line.split("//", 1)[0] for line in text.splitlines())


def paths(text: str):
    """Every `crate::...` path, with `{...}` groups expanded one level at a time."""
    for m in re.finditer(r"\bcrate((?:::\w+)+)(::\{)?", text):
        head = [p for p in m.group(1).split("::") if p]
        if m.group(2):
            depth, start, i = 1, m.end(), m.end()
            while i < len(text) and depth:
                depth += {"{": 1, "}": -1}.get(text[i], 0)
                i += 1
            for item in split_group(text[start : i - 1]):
                yield head + [p for p in re.split(r"::|\s+as\s+", item) if p and p != "{"]
        else:
            yield head


def split_group(group: str):
    depth, item = 0, ""
    for ch in group:
        if ch == "," and depth == 0:
            yield item.strip()
            item = ""
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        item += ch
    if item.strip():
        yield item.strip()


def circles(crate: Path):
    src = crate / "src"
    files = {module_of(src, f): f for f in src.rglob("*.rs")}
    edges = {m: {} for m in files}
    for m, f in files.items():
        for p in paths(code(f.read_text())):
            target = ()
            for n in range(len(p), 0, -1):
                if tuple(p[:n]) in files:
                    target = tuple(p[:n])
                    break
            related = target[: len(m)] == m or m[: len(target)] == target
            if not related:
                edges[m].setdefault(target, "crate::" + "::".join(p))
    # Tarjan's strongly connected components.
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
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

    sys.setrecursionlimit(10000)
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out, edges


def name(m: tuple) -> str:
    return "::".join(m) or "(root)"


def main() -> int:
    found = 0
    for arg in sys.argv[1:]:
        crate = Path(arg)
        comps, edges = circles(crate)
        for comp in comps:
            found += 1
            print(f"{crate}: import circle between {', '.join(name(m) for m in comp)}")
            for m in comp:
                for t, via in edges[m].items():
                    if t in comp:
                        print(f"  {name(m)} uses {via}")
                        break
    if found:
        return 1
    print(f"no import circles in {len(sys.argv) - 1} crates")
    return 0


if __name__ == "__main__":
    sys.exit(main())
