#!/usr/bin/env python3
"""No include cycle and no call cycle among the C files of a folder.

  include_cycles.py DIR...    one TAP test per DIR (e.g. server core)

A module is a .c file with its header: foo.h beside it, or the header
that declares mostly functions foo.c defines (core/include/core/warp.h
and core/warp/warp.c); a header of no module passes its includes through.
Module A depends on module B when a file of A includes a header of B
(`#include "..."` resolved inside DIR; headers from other folders are not
counted) or when A's .c files name a function that B's .c files define
without `static` (a call, or a pointer taken to it). Each DIR's graph must
be acyclic: a cycle is printed, shortest first, as `a -> b -> a`.
"""
import os
import re
import sys

SOURCE = ('.c', '.h')
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
DEFINE = re.compile(r'^([A-Za-z_]\w*)\s*\(', re.M)
WORD = re.compile(r'[A-Za-z_]\w*')
# a tag names a type, not the function of the same name (struct om_fcodec_rect
# and om_fcodec_rect())
TAG = re.compile(r'\b(?:struct|union|enum)\s+[A-Za-z_]\w*')
# comments, then string and character literals (which may hold "/*")
NOISE = re.compile(r'/\*.*?\*/|//[^\n]*|"(?:\\.|[^"\\\n])*"|'
                   r"'(?:\\.|[^'\\\n])*'", re.S)


def sources(top):
    for root, dirs, files in os.walk(top):
        dirs.sort()
        for f in sorted(files):
            if f.endswith(SOURCE):
                yield os.path.join(root, f)


def stem(path):
    return os.path.splitext(os.path.basename(path))[0]


def resolve(name, here, files):
    """The file inside the tree that `#include "name"` in `here` means."""
    local = os.path.normpath(os.path.join(os.path.dirname(here), name))
    if local in files:
        return local
    hits = [f for f in files if f.endswith(os.sep + name)]
    return hits[0] if len(hits) == 1 else None


def strip(text):
    """The text without comments and literals, keeping the line breaks."""
    def blank(m):
        s = m.group(0)
        return '\n' * s.count('\n') + ('""' if s[0] == '"' else ' ')
    return NOISE.sub(blank, text)


def exported(text):
    """Functions the file defines without `static` (STYLE.md puts the
    return type on its own line, so the name starts a line)."""
    names = set()
    lines = text.split('\n')
    for i, line in enumerate(lines):
        m = DEFINE.match(line)
        if not m or m.group(1).startswith('__') or m.group(1) in (
                'if', 'for', 'while', 'switch', 'return', 'sizeof'):
            continue
        j = i - 1
        while j >= 0 and not lines[j].strip():
            j -= 1
        prev = lines[j] if j >= 0 else ''
        # a definition, not a call or a declaration: its body follows
        rest = '\n'.join(lines[i:i + 12])
        body, semi = rest.find('{'), rest.find(';')
        if body < 0 or 0 <= semi < body or re.search(r'\bstatic\b', prev):
            continue
        names.add(m.group(1))
    return names


def graph(top):
    files = set(os.path.normpath(f) for f in sources(top))
    raw = {f: open(f, encoding='utf-8', errors='replace').read()
           for f in files}
    text = {f: strip(raw[f]) for f in files}
    edges = {}
    why = {}

    def add(a, b, reason):
        if a != b:
            edges.setdefault(a, set()).add(b)
            why.setdefault((a, b), reason)

    def name(f):
        return os.path.splitext(os.path.relpath(f, top))[0]

    owner = {}
    for f in sorted(files):
        if f.endswith('.c'):
            for fn in exported(text[f]):
                owner.setdefault(fn, name(f))
    # A header belongs to the .c of its stem beside it, else to the module
    # that defines most of the functions it declares (core/include/core/
    # warp.h to warp/warp.c). One that declares none of them (server.h,
    # warp_priv.h) is no module: including it includes what it includes.
    module = {}
    for f in files:
        if f.endswith('.c'):
            module[f] = name(f)
            continue
        twin = os.path.splitext(f)[0] + '.c'
        if twin in files:
            module[f] = name(twin)
            continue
        votes = {}
        for fn in re.findall(r'\b([A-Za-z_]\w*)\s*\(', text[f]):
            if fn in owner:
                votes[owner[fn]] = votes.get(owner[fn], 0) + 1
        if votes:
            module[f] = max(sorted(votes), key=lambda m: votes[m])
    includes = {f: [t for t in (resolve(n, f, files)
                                for n in INCLUDE.findall(raw[f])) if t]
                for f in files}

    def reached(f, trail):
        for t in includes[f]:
            if t in module:
                yield t, trail + [t]
            elif t not in trail:
                yield from reached(t, trail + [t])

    for f in sorted(files):
        if f not in module:
            continue
        edges.setdefault(module[f], set())
        for target, trail in reached(f, [f]):
            add(module[f], module[target], os.path.relpath(f, top) +
                ''.join(' includes "%s"' % os.path.relpath(t, top)
                        for t in trail[1:]))
    for f in sorted(files):
        if not f.endswith('.c'):
            continue
        for fn in sorted(set(WORD.findall(TAG.sub(' ', text[f])))):
            if fn in owner:
                add(module[f], owner[fn], '%s uses %s()' %
                    (os.path.relpath(f, top), fn))
    return edges, why


def cycles(edges):
    """One shortest cycle through each module that lies on one."""
    found = []
    seen = set()
    for start in sorted(edges):
        if start in seen:
            continue
        # breadth-first from start's successors back to start
        prev = {start: None}
        queue = [start]
        path = None
        while queue and path is None:
            nxt = []
            for a in queue:
                for b in sorted(edges.get(a, ())):
                    if b == start:
                        path = [b]
                        while a is not None:
                            path.append(a)
                            a = prev[a]
                        path.reverse()
                        break
                    if b not in prev:
                        prev[b] = a
                        nxt.append(b)
                if path:
                    break
            queue = nxt
        if path:
            found.append(path)
            seen.update(path)
    found.sort(key=len)
    return found


def main(argv):
    if len(argv) < 2:
        print('usage: include_cycles.py DIR...', file=sys.stderr)
        return 2
    print('1..%d' % (len(argv) - 1))
    bad = 0
    for n, top in enumerate(argv[1:], 1):
        if not os.path.isdir(top):
            print('not ok %d - %s: not a directory' % (n, top))
            bad += 1
            continue
        edges, why = graph(top)
        found = cycles(edges)
        name = os.path.basename(os.path.normpath(top))
        if not found:
            print('ok %d - %s: no include or call cycle among %d modules' %
                  (n, name, len(edges)))
            continue
        bad += 1
        print('not ok %d - %s: %d cycles' % (n, name, len(found)))
        for path in found:
            print('# ' + ' -> '.join(path))
            for a, b in zip(path, path[1:]):
                print('#     %s' % why[(a, b)])
    return 1 if bad else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
