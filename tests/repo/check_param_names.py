#!/usr/bin/env python3
"""A parameter's flag is its field's name (docs/ARCHITECTURE.md "Parameters").

Every entry of a describe() table, `.real("flag", &Params::field, ...)` (also .integer, .boolean,
.choice), pairs a CLI flag and JSON key with a struct field. The flag is the field's name in kebab
case, with its group's prefix where a command takes several groups and without a unit suffix. A
flag that says more than its field does is listed below with the field, so a new parameter follows
the rule and a renamed one keeps this list true (an entry that no longer exists fails too).

Usage: check_param_names.py SOURCE_DIR
"""
import os
import re
import sys

PREFIXES = ["", "level-", "icp-", "seg-", "graph-", "eps-", "verify-"]
SUFFIXES = ["", "_deg", "_px", "_probability"]

# (Params struct, flag): field. Each flag names what it sets where the field's name is shorter or
# internal; the table pairs them.
DIFFERENT = {
    ("EvaluationParams", "hit-margin"): "margin",
    ("DetectionParams", "scene-adjacency"): "adjacency_distance",
    ("ViewsParams", "sensor-height"): "height",
    ("ViewsParams", "start-angle"): "start_deg",
    ("ViewsParams", "pose-error"): "pose_error_translation",
    ("ViewsParams", "pose-error-deg"): "pose_error_rotation_deg",
    ("ScenesParams", "distractors"): "distractor_probability",
    ("ScenesParams", "mesh-share"): "mesh_probability",
    ("ScenesParams", "arrangements"): "arrangement_probability",
    ("SegmentParams", "seg-floor"): "floor_threshold",
    ("RegistrationParams", "icp"): "method",
    ("RegistrationParams", "icp-floor"): "floor_height",
    ("RegistrationParams", "icp-iterations"): "max_iterations",
    ("RegistrationParams", "max-correction"): "max_translation",
    ("RegistrationParams", "max-correction-deg"): "max_rotation_deg",
    ("GraphParams", "eps-height"): "default_height_eps",
    ("GraphParams", "eps-height-std"): "default_std_eps",
    ("GraphParams", "eps-area"): "default_area_eps",
    ("LevelParams", "level"): "mode",
    ("LevelParams", "level-distance"): "distance_threshold",
    ("LevelParams", "level-max-angle"): "max_prior_angle_deg",
    ("LevelParams", "level-min-floor"): "min_floor_fraction",
    ("LevelParams", "level-iterations"): "ransac_iterations",
    ("LevelParams", "level-max-below"): "max_below_fraction",
    ("AuthorParams", "full-view-share"): "full_view_area_share",
    ("VerifyParams", "verify-tolerance"): "surface_tol",
    ("VerifyParams", "verify-reach"): "refine_reach",
    ("VerifyParams", "verify-iterations"): "refine_iterations",
}

ENTRY = re.compile(r'\.(?:real|integer|boolean|choice)\(\s*"([a-z0-9-]+)",\s*&([A-Za-z]+)::([a-z_0-9]+)')


def follows_rule(flag, field):
    for suffix in SUFFIXES:
        if suffix and not field.endswith(suffix):
            continue
        base = (field[: -len(suffix)] if suffix else field).replace("_", "-")
        if any(flag == prefix + base for prefix in PREFIXES):
            return True
    return False


def main():
    root = sys.argv[1]
    entries = []
    for folder in ("core", "cli", "ui", "bench"):
        for dirpath, _, files in os.walk(os.path.join(root, folder)):
            for name in files:
                if name.endswith((".cpp", ".h")):
                    text = open(os.path.join(dirpath, name), encoding="utf-8").read()
                    entries += [(m.group(2), m.group(1), m.group(3)) for m in ENTRY.finditer(text)]
    problems = []
    seen = set()
    for params, flag, field in entries:
        seen.add((params, flag))
        listed = DIFFERENT.get((params, flag))
        if listed is not None:
            if listed != field:
                problems.append(f"{params} --{flag}: listed for field {listed}, the table says {field}")
        elif not follows_rule(flag, field):
            problems.append(f"{params} --{flag}: field {field} (name the flag after it, or list the pair here)")
    problems += [f"{p} --{f}: listed but in no describe() table" for (p, f) in DIFFERENT if (p, f) not in seen]
    if len(entries) < 150:
        problems.append(f"only {len(entries)} parameter entries found: is the pattern still right?")
    for p in problems:
        print("check_param_names:", p)
    print(f"check_param_names: {len(entries)} parameters, {len(DIFFERENT)} named beyond their field")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
