#!/usr/bin/env python3
"""Applies one tests/mutations/*.mut to a source file (tests/mutate.sh), or with --check only
says whether it would apply: each '- ' text must occur exactly once, in order of the pairs.
Usage: mutation_apply.py [--check] SOURCE MUTATION"""
import sys

args = sys.argv[1:]
check = bool(args) and args[0] == "--check"
if check:
    args = args[1:]
if len(args) != 2:
    sys.exit(__doc__)
path, mut = args
src = open(path).read()
pairs, cur = [], None
for line in open(mut).read().splitlines():
    if line.startswith("- "):
        cur = line[2:]
    elif line.startswith("+ ") or line == "+":
        if cur is None:
            sys.exit(f"{mut}: '+' without '-'")
        pairs.append((cur.replace("\\n", "\n"), line[2:].replace("\\n", "\n")))
        cur = None
if not pairs:
    sys.exit(f"{mut}: no -/+ pair")
for old, new in pairs:
    n = src.count(old)
    if n != 1:
        sys.exit(f"{mut}: '{old}' occurs {n} times in {path}")
    src = src.replace(old, new)
if not check:
    open(path, "w").write(src)
