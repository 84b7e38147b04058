#!/usr/bin/env python3
"""Layout limits: source files over 700 lines (tests aside) and functions over
120 lines in src/. Prints each offender; exits 1 when there is any.

    scripts/layout_check.py [--max-file 700] [--max-fn 120]
"""
import os, re, sys

MAX_FILE = 700
MAX_FN = 120
args = sys.argv[1:]
if "--max-file" in args:
    MAX_FILE = int(args[args.index("--max-file") + 1])
if "--max-fn" in args:
    MAX_FN = int(args[args.index("--max-fn") + 1])

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
bad = 0
fn_re = re.compile(r"^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?(extern\s+\"C\"\s+)?fn\s+(\w+)")
for dirpath, _, files in os.walk(root):
    for f in sorted(files):
        if not f.endswith(".rs"):
            continue
        path = os.path.join(dirpath, f)
        rel = os.path.relpath(path, os.path.join(root, ".."))
        lines = open(path, encoding="utf-8").read().split("\n")
        # Test code: a `#[cfg(test)]` module to the end of the file, or a whole test file.
        is_test_file = "/tests/" in rel or rel.endswith("_tests.rs") or rel.endswith("/tests.rs")
        code_end = len(lines)
        for i, l in enumerate(lines):
            if l.startswith("#[cfg(test)]"):
                # Only an inline test module (`mod x {`) ends the code; a `#[cfg(test)]` before a
                # declaration (`mod tests;`) ends nothing.
                nxt = next(
                    (m.strip() for m in lines[i + 1 :] if m.strip() and not m.strip().startswith("#[")),
                    "",
                )
                if re.match(r"(pub(\([a-z]+\))? )?mod [a-z_0-9]+\s*\{", nxt):
                    code_end = i
                    break
        if is_test_file:
            continue
        if code_end > MAX_FILE:
            print(f"{rel}: {code_end} lines outside tests (limit {MAX_FILE})")
            bad += 1
        for i in range(code_end):
            m = fn_re.match(lines[i])
            if not m or lines[i].rstrip().endswith(";"):
                continue
            indent = m.group(1)
            # the body closes at the first line that is `indent}`
            for j in range(i + 1, code_end):
                if lines[j] == indent + "}":
                    n = j - i + 1
                    if n > MAX_FN:
                        print(f"{rel}:{i+1}: fn {m.group(7)} is {n} lines (limit {MAX_FN})")
                        bad += 1
                    break
sys.exit(1 if bad else 0)
