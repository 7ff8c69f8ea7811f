#!/usr/bin/env python3
"""The shipped models are what scripts/make-models makes with the current code.

The models/ folder is an output of the pipeline (docs/DETECTION.md "Shipped models"). A change to
extraction, registration or authoring that moves a model's numbers must regenerate them
(`cmake --build build --target models`); otherwise the detector is measured against models no
user can make. The script is deterministic: only the timings differ from run to run.

Usage: test_models_reproducible.py FURNIGRAPH_CLI SOURCE_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

CLI, SOURCE = sys.argv[1], sys.argv[2]
TIMINGS = {"time_ms"}
TOLERANCE = 1e-6  # a micrometre, a millionth of a weight: float noise, not a change of the pipeline


def first_difference(a, b, path="$"):
    """The JSON path of the first difference between a and b (timings left out), or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in TIMINGS:
                continue
            if k not in a or k not in b:
                return f"{path}.{k}: only in {'the shipped' if k in a else 'the new'} model"
            d = first_difference(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items shipped, {len(b)} made now"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    if isinstance(a, float) and isinstance(b, (int, float)) or isinstance(b, float) and isinstance(a, (int, float)):
        return None if abs(a - b) <= TOLERANCE else f"{path}: shipped {a!r}, made now {b!r}"
    return None if a == b else f"{path}: shipped {a!r}, made now {b!r}"


class ShippedModels(unittest.TestCase):
    def test_make_models_reproduces_them(self):
        shipped = os.path.join(SOURCE, "models")
        with tempfile.TemporaryDirectory() as out:
            env = dict(os.environ, FURNIGRAPH_CLI=CLI)
            run = subprocess.run([os.path.join(SOURCE, "scripts", "make-models"), out], env=env,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            self.assertEqual(run.returncode, 0, run.stderr)
            names = sorted(os.listdir(shipped))
            self.assertEqual(names, sorted(os.listdir(out)), "the shipped files are not the files the script makes")
            hint = " -- regenerate them: cmake --build build --target models"
            for name in names:
                a, b = os.path.join(shipped, name), os.path.join(out, name)
                if name.endswith(".fgm.json"):
                    with open(a) as fa, open(b) as fb:
                        d = first_difference(json.load(fa), json.load(fb))
                    self.assertIsNone(d, f"models/{name} is not what scripts/make-models makes now: {d}{hint}")
                else:
                    with open(a, "rb") as fa, open(b, "rb") as fb:
                        self.assertTrue(fa.read() == fb.read(), f"models/{name} differs from what the script makes{hint}")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
