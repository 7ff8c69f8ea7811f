#!/usr/bin/env python3
"""Fails when a source, script, test or doc names a numbered work period (docs are reference:
what was tried and when belongs in the git history, not in the repository; the guide's "How we
want the code and docs").

    check_worklog_refs.py SOURCE_DIR
"""
import os
import re
import sys

# Built from parts so that this file does not match itself.
WORD = "ses" + "sion"
PATTERN = re.compile(r"\b" + WORD + r"s?[ -]?\d+", re.IGNORECASE)
DIRS = ["app", "bench", "cli", "core", "docs", "resources", "scripts", "tests", "ui", ".ci"]
FILES = ["README.md", "CMakeLists.txt", "CMakePresets.json"]
TEXT = {".cpp", ".h", ".hpp", ".py", ".md", ".txt", ".cmake", ".json", ".sh", ".in", ".ui", ".qrc", ""}
SKIP_DIRS = {"data", "corpus", "build", "__pycache__"}


def candidates(root):
    for f in FILES:
        p = os.path.join(root, f)
        if os.path.isfile(p):
            yield p
    for d in DIRS:
        for base, dirs, files in os.walk(os.path.join(root, d)):
            dirs[:] = [x for x in dirs if x not in SKIP_DIRS]
            for f in files:
                if os.path.splitext(f)[1] in TEXT:
                    yield os.path.join(base, f)


def main():
    root = sys.argv[1]
    found = []
    for path in candidates(root):
        try:
            with open(path, encoding="utf-8") as fh:
                for n, line in enumerate(fh, 1):
                    if PATTERN.search(line):
                        found.append("%s:%d: %s" % (os.path.relpath(path, root), n, line.strip()[:120]))
        except (UnicodeDecodeError, OSError):
            continue  # binary or unreadable: not text we write
    for f in found:
        print(f)
    if found:
        print("%d numbered work-period reference(s): say what the code does, not when it changed" % len(found))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
