#!/usr/bin/env python3
"""Fails when a C++ file of the repository is not formatted as .clang-format says (clang-format
14, Debian 12's; scripts/packages.txt installs it). Format with:

    clang-format-14 -i FILE...

    check_format.py CLANG_FORMAT SOURCE_DIR
"""
import os
import subprocess
import sys

DIRS = ["app", "bench", "cli", "core", "tests", "ui"]
SKIP_DIRS = {"data", "corpus", "build", "__pycache__"}


def sources(root):
    for d in DIRS:
        for base, dirs, files in os.walk(os.path.join(root, d)):
            dirs[:] = [x for x in dirs if x not in SKIP_DIRS]
            for f in sorted(files):
                if f.endswith((".cpp", ".h", ".hpp", ".cc")):
                    yield os.path.join(base, f)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    exe, root = sys.argv[1], sys.argv[2]
    files = list(sources(root))
    bad = []
    for i in range(0, len(files), 40):
        chunk = files[i:i + 40]
        p = subprocess.run([exe, "--style=file", "--dry-run", "--Werror"] + chunk, cwd=root, capture_output=True,
                           text=True)
        if p.returncode != 0:
            bad += sorted({line.split(":")[0] for line in p.stderr.splitlines() if ": error:" in line})
    for f in bad:
        print("check_format: %s is not formatted (clang-format-14 -i %s)" % (os.path.relpath(f, root),
                                                                            os.path.relpath(f, root)), file=sys.stderr)
    print("check_format: %d files, %d not formatted" % (len(files), len(bad)))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
