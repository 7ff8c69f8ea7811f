#!/usr/bin/env python3
"""End-to-end tests of furnigraph-cli: exit codes, one-line messages, no partial output, JSON.
Run by CTest: test_cli.py CLI DATA_DIR"""
import json, math, os, shutil, struct, subprocess, sys, tempfile, unittest

CLI = DATA = None


def run(*args, timeout=300):
    p = subprocess.run([CLI, *args], capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def slurp(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def spit(path, data):
    with open(path, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)


def load_json(path):
    return json.loads(slurp(path))


# Where the JSON outputs may hold null: "no component assigned", "no subgraph matched". Anywhere else a
# null is a NaN that nlohmann::json wrote as null (docs/RELIABILITY.md: no NaN in any output).
NULL_OK = {"component", "best_subgraph", "secondary_to", "free_outline", "border_px", "front", "verification"}


def nan_free(doc, path=""):
    """The paths of nulls (outside NULL_OK) and non-finite numbers in a parsed JSON document."""
    bad = []
    if doc is None:
        if path.rsplit(".", 1)[-1] not in NULL_OK:
            bad.append(path)
    elif isinstance(doc, float) and (doc != doc or doc in (float("inf"), float("-inf"))):
        bad.append(path)
    elif isinstance(doc, dict):
        for k, v in doc.items():
            bad += nan_free(v, path + "." + k)
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            bad += nan_free(v, "%s[%d]" % (path, i))
    return bad


def real(name):
    return os.path.join(DATA, "real", name)


REAL = ["office1.pcd", "region_growing_rgb_tutorial.pcd", "capture0001.pcd", "table_scene_mug_stereo_textured.pcd",
        "table_scene_lms400_downsampled.pcd", "five_people.pcd", "tum/TUM_depth.png"]


def pcd(data_kind, body, wh="WIDTH 10\nHEIGHT 1\nPOINTS 10"):
    return (b"# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n" + wh.encode() +
            b"\nVIEWPOINT 0 0 0 1 0 0 0\nDATA " + data_kind.encode() + b"\n" + body)


BAD = {
    "empty.pcd": b"",
    "truncated.pcd": pcd("binary", b"\0" * 100),
    "truncated_ascii.pcd": pcd("ascii", b"1 2 3\n"),
    "truncated_compressed.pcd": pcd("binary_compressed", struct.pack("<II", 50, 120) + b"abc"),
    "mismatch.pcd": pcd("binary", b"\0" * 240, "WIDTH 10\nHEIGHT 2\nPOINTS 10"),
    "huge.pcd": pcd("binary", b"\0" * 12, "WIDTH 4000000000\nHEIGHT 4000000000\nPOINTS 1"),
    "unknown_data.pcd": pcd("binary_zstd", b"\0" * 120),
    "magic.pcd": b"\x89PNG\r\n\x1a\nnot a cloud at all",
    "all_nan.pcd": pcd("binary", struct.pack("<9f", *[float("nan")] * 9), "WIDTH 3\nHEIGHT 1\nPOINTS 3"),
    "inf.pcd": pcd("binary", struct.pack("<9f", 1, 2, 3, float("inf"), 5, 6, 7, 8, 9), "WIDTH 3\nHEIGHT 1\nPOINTS 3"),
    "one_point.pcd": pcd("ascii", b"1 2 3\n", "WIDTH 1\nHEIGHT 1\nPOINTS 1"),
    "bad.ply": b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\n"
               b"property float z\nend_header\n" + b"\0" * 12,
    "not_depth.png": b"this is no png",
}


class Corpus(unittest.TestCase):
    """The generalization corpus through the CLI: corpus pieces, the reserved refusal, the
    time-of-flight profile, and evaluate's tune/validation report."""

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_corpus_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_views_of_a_corpus_piece_and_the_reserved_refusal(self):
        out = os.path.join(self.tmp, "v")
        rc, text, err = run("simulate", "views", "--piece", "Scopia#33", "--count", "2", "--out", out)
        self.assertEqual(rc, 0, err)
        gt = load_json(os.path.join(out, "views.json"))
        piece = [o for o in gt["objects"] if o["kind"] == "furniture"][0]
        self.assertEqual((piece["class"], piece["instance"]), ("center_table", "Scopia#33"))
        self.assertIn(piece["split"], ("tune", "validation"))
        for args, word in ((["--piece", "BlendSwap-CC-0#93"], "reserved"), (["--piece", "Scopia#99999"], "corpus table"),
                           (["--piece", "Scopia#33", "--catalogs", "/no/such/dir"], "sweethome3d-furniture")):
            d = os.path.join(self.tmp, "refused")
            rc, _, err = run("simulate", "views", *args, "--out", d)
            self.assertEqual(rc, 2, args)
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn(word, err)
            self.assertFalse(os.path.exists(d), "nothing is left behind")

    def test_the_tof_profile_keeps_the_options_given(self):
        out = os.path.join(self.tmp, "t")
        rc, _, err = run("simulate", "views", "--furniture", "chair", "--profile", "tof", "--max-range", "2.5",
                         "--count", "1", "--out", out)
        self.assertEqual(rc, 0, err)
        info = json.loads(run("info", os.path.join(out, "view_00.pcd"), "--json", "-")[1])
        self.assertEqual((info["width"], info["height"]), (512, 424))
        self.assertLessEqual(info["bounds"]["max"][2], 2.5 + 1e-6)

    def scenes(self, split, name):
        d = os.path.join(self.tmp, name)
        rc, _, err = run("-q", "simulate", "scenes", "--split", split, "--count", "2", "--seed", "3", "--min-objects", "2",
                         "--out", d)
        self.assertEqual(rc, 0, err)
        return d

    def test_evaluate_reports_tune_and_validation_side_by_side(self):
        mixed = os.path.join(self.tmp, "mixed")
        os.makedirs(mixed)
        for k, split in enumerate(("tune", "validation")):
            d = self.scenes(split, split)
            for j in range(2):
                gt = load_json(os.path.join(d, "scene_%03d.json" % j))
                for o in gt["objects"]:
                    if o["kind"] in ("furniture", "distractor"):
                        self.assertEqual(o["split"], split)
                        self.assertAlmostEqual(math.hypot(*o["front"]), 1.0, places=5)
                        self.assertAlmostEqual(o["front"][0], math.sin(o["yaw"]), places=5)
                name = "scene_%03d" % (2 * k + j)
                gt["file"] = name + ".pcd"
                spit(os.path.join(mixed, name + ".json"), json.dumps(gt))
                shutil.copy(os.path.join(d, "scene_%03d.pcd" % j), os.path.join(mixed, name + ".pcd"))
        out = os.path.join(self.tmp, "eval.json")
        rc, text, err = run("evaluate", "--models", MODELS, "--json", out, mixed)
        self.assertEqual(rc, 0, err)
        doc = load_json(out)
        self.assertEqual(set(doc["splits"]), {"tune", "validation"})
        self.assertEqual([s["split"] for s in doc["scenes"]], ["tune", "tune", "validation", "validation"])
        for split in ("tune", "validation"):
            self.assertEqual(doc["splits"][split]["scenes"], 2)
        # The whole set is the sum of its splits; the gap is tune F1 - validation F1.
        for key in ("tp", "fp", "fn"):
            self.assertEqual(doc["overall"][key], sum(doc["splits"][s]["overall"][key] for s in ("tune", "validation")))
        self.assertAlmostEqual(doc["f1_gap"]["overall"],
                               doc["splits"]["tune"]["overall"]["f1"] - doc["splits"]["validation"]["overall"]["f1"])
        self.assertIn("gap", text)
        tps = [d for s in doc["scenes"] for d in s["detections"] if d["verdict"] == "true_positive"]
        self.assertTrue(tps, "the shipped library finds some of the corpus pieces")
        for d in tps:
            self.assertEqual(set(d["pose_error"]), {"center", "side_long", "side_short", "height", "axis_deg"})
            self.assertLessEqual(d["pose_error"]["axis_deg"], 90.0)
        self.assertEqual(doc["pose_error_median"]["true_positives"], len(tps))

    def test_the_real_clouds_annotations_evaluate_on_their_own(self):
        truth = os.path.join(DATA, "real", "truth")
        out = os.path.join(self.tmp, "real.json")
        rc, text, err = run("evaluate", "--models", MODELS, "--json", out, truth)
        self.assertEqual(rc, 0, err)
        doc = load_json(out)
        self.assertEqual(set(doc["splits"]), {"real"})
        names = sorted(os.path.basename(s["file"]) for s in doc["scenes"])
        self.assertEqual(names, ["TUM_depth.png", "capture0001.pcd", "five_people.pcd", "office1.pcd",
                                 "region_growing_rgb_tutorial.pcd"])
        self.assertEqual(doc["level_failed"], 0)
        # Every annotated piece is judged, expected as its annotation says.
        for s in doc["scenes"]:
            gt = load_json(os.path.join(truth, "scene_" + {"TUM_depth.png": "tum"}.get(
                os.path.basename(s["file"]), os.path.splitext(os.path.basename(s["file"]))[0]) + ".json"))
            pieces = {o["id"]: o for o in gt["objects"] if o["kind"] == "furniture"}
            self.assertEqual({p["id"]: p["expected"] for p in s["furniture"]},
                             {i: o["expected"] for i, o in pieces.items()}, s["file"])
        self.assertGreaterEqual(doc["overall"]["tp"] + doc["overall"]["fn"], 3)  # the three chairs in view

    def test_a_scene_without_floor_is_bad_input_unless_keep_going(self):
        d = self.scenes("validation", "v")
        gt = load_json(os.path.join(d, "scene_001.json"))
        expected_pieces = [o for o in gt["objects"] if o["kind"] == "furniture"]
        # Two planes whose normals are far from the sensor's up axis (-y): a usable cloud with no
        # floor to find.
        body = "".join("0 %.2f %.2f\n%.2f %.2f 2\n" % (0.04 * i, 0.04 * j, 0.04 * i + 0.1, 0.04 * j)
                       for i in range(50) for j in range(25)).encode()
        with open(os.path.join(d, "scene_001.pcd"), "wb") as f:
            f.write(pcd("ascii", body, "WIDTH 2500\nHEIGHT 1\nPOINTS 2500"))
        out = os.path.join(self.tmp, "e.json")
        rc, _, err = run("evaluate", "--models", MODELS, "--json", out, d)
        Cli.assertBadInput(self, rc, err, "scene_001.pcd")
        self.assertFalse(os.path.exists(out))
        rc, _, err = run("evaluate", "--keep-going", "--models", MODELS, "--json", out, d)
        self.assertEqual(rc, 0, err)
        doc = load_json(out)
        self.assertEqual(doc["level_failed"], 1)
        bad = doc["scenes"][1]
        self.assertIn("no floor", bad["level_failed"])
        self.assertEqual(bad["detections"], [])
        self.assertEqual(len(bad["furniture"]), len(expected_pieces))
        self.assertEqual(len(bad["missed"]), sum(p["expected"] for p in bad["furniture"]))


class Cli(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_cli_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def assertBadInput(self, rc, err, name):
        lines = [l for l in err.strip().splitlines() if l.strip()]
        self.assertEqual(rc, 2, f"{name}: exit {rc}, stderr {err!r}")
        self.assertEqual(len(lines), 1, f"{name}: stderr must be one line, got {lines}")
        self.assertIn(os.path.basename(name), lines[0])

    def test_version_and_help(self):
        rc, out, _ = run("--version")
        self.assertEqual(rc, 0)
        self.assertRegex(out, r"furnigraph-cli \d+\.\d+\.\d+")
        for cmd in ("info", "level", "extract", "simulate", "model"):
            rc, out, _ = run(cmd, "--help")
            self.assertEqual(rc, 0, cmd)
            self.assertIn("--", out)
        rc, out, _ = run("level", "--help")
        self.assertIn("--level-voxel", out)  # generated from LevelParams::describe()
        self.assertIn("default 0.03 m", out)

    def test_no_command_and_unknown_option_are_usage_errors(self):
        for args in ([], ["info"], ["frobnicate"], ["frobnicate", "--help"], ["--quiet", "frobnicate"],
                     ["info", real("office1.pcd"), "--no-such-flag"]):
            rc, _, err = run(*args)
            self.assertEqual(rc, 2, args)
            self.assertEqual(len(err.strip().splitlines()), 1, (args, err))

    def test_info_on_every_real_cloud(self):
        for name in REAL:
            js = self.path(os.path.basename(name) + ".json")
            rc, out, err = run("info", real(name), "--json", js)
            self.assertEqual(rc, 0, f"{name}: {err}")
            self.assertIn("points", out)
            d = load_json(js)
            self.assertEqual(nan_free(d), [], name)
            self.assertGreater(d["finite_points"], 1000)
            self.assertEqual(len(d["bounds"]["min"]), 3)
            self.assertIn("level", d["level"])
        d = load_json(self.path("office1.pcd.json"))
        self.assertTrue(d["organized"])
        self.assertEqual((d["width"], d["height"]), (640, 480))
        self.assertFalse(d["level"]["level"])

    def test_level_every_real_cloud_then_it_is_level(self):
        for name in REAL:
            out_pcd = self.path(os.path.basename(name) + ".pcd")
            rc, out, err = run("level", real(name), "--out", out_pcd, "--json", out_pcd + ".json")
            if name == "table_scene_mug_stereo_textured.pcd":  # a table top, no floor in view
                self.assertBadInput(rc, err, name)
                self.assertIn("no floor", err)
                self.assertFalse(os.path.exists(out_pcd))
                continue
            self.assertEqual(rc, 0, f"{name}: {err}")
            rep = load_json(out_pcd + ".json")
            self.assertTrue(rep["levelled"] or rep["was_level"])
            self.assertEqual(rep["warnings"], [], name)
            self.assertNotIn("warning", err, name)
            self.assertEqual(len(rep["transform"]), 4)
            rc, out, err = run("info", out_pcd, "--json", "-")
            self.assertEqual(rc, 0, err)
            self.assertTrue(json.loads(out)["level"]["level"], f"{name} is not level after `level`")

    def test_bad_inputs_exit_2_with_one_line_and_leave_nothing(self):
        for name, data in BAD.items():
            f = self.path(name)
            spit(f, data)
            out = self.path("out_" + name + ".pcd")
            js = self.path("out_" + name + ".json")
            for args in (["info", f, "--json", js], ["level", f, "--out", out, "--json", js], ["extract", f, "--json", js],
                         ["detect", "--models", MODELS, "--json", js, f]):
                rc, _, err = run(*args)
                self.assertBadInput(rc, err, name)
                self.assertFalse(os.path.exists(out), f"{args}: output left behind")
                self.assertFalse(os.path.exists(js), f"{args}: json left behind")
        self.assertEqual(sorted(os.listdir(self.tmp)), sorted(BAD), "no temporary files left")

    def test_missing_file_and_directory(self):
        for f in (self.path("missing.pcd"), self.tmp):
            rc, _, err = run("info", f)
            self.assertEqual(rc, 2)
            self.assertEqual(len(err.strip().splitlines()), 1)

    def test_level_warns_of_a_floor_far_below_the_sensor(self):
        # An organized cloud seen from its origin with its floor 4 m below it: levelled, exit 0, but
        # the floor it found is implausible, and every command that levels says so.
        pts = [(-1 + 0.02 * (k % 100), -1 + 0.02 * (k // 100), -4.0) for k in range(6000)]
        pts += [(0.3 + 0.02 * (k % 20), 0.02 * (k // 20), -3.55) for k in range(400)]  # a box's top
        f = self.path("deep.pcd")
        spit(f, "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 80\nHEIGHT 80\n"
                "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6400\nDATA ascii\n" + "".join("%g %g %g\n" % p for p in pts))
        out_pcd = self.path("deep_level.pcd")
        rc, out, err = run("level", f, "--up", "+z", "--out", out_pcd, "--json", out_pcd + ".json")
        self.assertEqual(rc, 0, err)
        self.assertRegex(err, r"furnigraph-cli: warning: .*deep.pcd: the floor found lies 4\.0 m below the sensor")
        self.assertEqual(len(load_json(out_pcd + ".json")["warnings"]), 1)
        rc, _, err = run("-q", "extract", f, "--up", "+z")
        self.assertEqual(rc, 0, err)
        self.assertIn("below the sensor", err, "warned with --quiet too")

    def test_level_refuses_to_overwrite_without_force(self):
        out = self.path("keep.pcd")
        spit(out, "precious")
        rc, _, err = run("level", real("region_growing_rgb_tutorial.pcd"), "--out", out)
        self.assertBadInput(rc, err, "keep.pcd")
        self.assertIn("--force", err)
        self.assertEqual(slurp(out), "precious")
        rc, _, err = run("level", real("region_growing_rgb_tutorial.pcd"), "--out", out, "--force")
        self.assertEqual(rc, 0, err)
        self.assertTrue(slurp(out, "rb").startswith(b"# .PCD"))

    def test_bad_parameter_values(self):
        for args in (["--level-voxel", "-1"], ["--level-voxel", "abc"], ["--up", "sideways"],
                     ["--level-max-planes", "2.5"]):
            rc, _, err = run("level", real("office1.pcd"), "--out", self.path("x.pcd"), *args)
            self.assertEqual(rc, 2, args)
            self.assertIn(args[0], err)
            self.assertEqual(len(err.strip().splitlines()), 1)
            self.assertFalse(os.path.exists(self.path("x.pcd")))

    def test_explicit_up_axis_and_off_mode(self):
        out = self.path("off.pcd")
        rc, out_text, err = run("level", real("office1.pcd"), "--out", out, "--level", "off", "--json", "-")
        self.assertEqual(rc, 0, err)
        d = json.loads(out_text)
        self.assertTrue(d["viewpoint_applied"])
        self.assertFalse(d["levelled"])
        # Levelling with -y as up (the optical frame's up without VIEWPOINT) on a file whose VIEWPOINT
        # flips y: up is then +y after VIEWPOINT, -y finds no floor.
        rc, _, err = run("level", real("office1.pcd"), "--out", self.path("wrong.pcd"), "--up", "-y")
        self.assertEqual(rc, 2)
        self.assertIn("no floor", err)

    def test_depth_image_intrinsics_and_colour(self):
        js = self.path("tum.json")
        rc, _, err = run("info", real("tum/TUM_depth.png"), "--color", real("tum/TUM_color.png"), "--json", js)
        self.assertEqual(rc, 0, err)
        self.assertTrue(load_json(js)["has_color"])
        rc, _, err = run("info", real("tum/TUM_depth.png"), "--depth-scale", "-3")
        self.assertEqual(rc, 2)
        self.assertIn("TUM_depth.png", err)


class Extract(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_extract_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_json_shape_table_and_points_out(self):
        js, pts = os.path.join(self.tmp, "c.json"), os.path.join(self.tmp, "parts")
        rc, out, err = run("extract", real("region_growing_rgb_tutorial.pcd"), "--json", js, "--points-out", pts)
        self.assertEqual(rc, 0, err)
        self.assertIn("horizontal", out)
        d = load_json(js)
        self.assertGreater(d["time_ms"], 0)
        self.assertTrue(d["components"])
        for c in d["components"]:
            self.assertIn(c["type"], ("horizontal", "vertical", "leg"))
            for k in ("height", "height_std", "area"):
                self.assertTrue(c[k] == c[k] and abs(c[k]) < 1e6, k)  # finite
            self.assertEqual(len(c["center"]), 3)
            self.assertEqual(len(c["pca"]["eigenvectors"]), 3)
        self.assertEqual(len(os.listdir(pts)), len(d["components"]))
        # The swivel chair's seat: an H plane 0.35-0.65 m up.
        self.assertTrue(any(c["type"] == "horizontal" and 0.35 < c["height"] < 0.65 for c in d["components"]))
        rc, _, err = run("extract", real("region_growing_rgb_tutorial.pcd"), "--json", js)
        self.assertEqual(rc, 2, "refuses to overwrite the JSON without --force")

    def test_simulated_table_gives_top_and_legs(self):
        views = os.path.join(self.tmp, "t")
        run("simulate", "views", "--furniture", "dining_table", "--count", "2", "--seed", "2", "--out", views)
        rc, out, err = run("extract", os.path.join(views, "view_01.pcd"), "--json", "-")
        self.assertEqual(rc, 0, err)
        d = json.loads(out)
        gt = [o for o in load_json(os.path.join(views, "views.json"))["objects"] if o["kind"] == "furniture"][0]
        tops = [c for c in d["components"] if c["type"] == "horizontal" and abs(c["height"] - gt["main_height"]) < 0.02]
        self.assertEqual(len(tops), 1, d["components"])
        self.assertGreaterEqual(sum(1 for c in d["components"] if c["type"] == "leg"), 3)

    def test_a_sparse_room_scan_gets_grids_of_its_spacing(self):
        # A fused room scan of 300 points per m^2 (about 5 cm apart): extract says the grids follow
        # the spacing and finds the pieces' tops; with --follow-spacing false it finds almost none.
        scenes = os.path.join(self.tmp, "s")
        rc, _, err = run("simulate", "scenes", "--count", "1", "--seed", "4", "--fused", "1", "--density-min", "300",
                         "--density-max", "300", "--viewpoint", "0", "--out", scenes)
        self.assertEqual(rc, 0, err)
        cloud = os.path.join(scenes, "scene_000.pcd")
        rc, out, err = run("extract", cloud)
        self.assertEqual(rc, 0, err)
        self.assertIn("cm apart: the grids scaled by", out)
        rc, out, err = run("extract", cloud, "--json", "-")
        d = json.loads(out)
        self.assertGreater(d["sampling"]["point_spacing"], 0.04)
        self.assertAlmostEqual(d["sampling"]["grid_scale"], d["sampling"]["point_spacing"] / 0.02, places=4)
        truth = load_json(os.path.join(scenes, "scene_000.json"))
        heights = [o["main_height"] for o in truth["objects"] if o["kind"] == "furniture" and "main_height" in o]
        self.assertTrue(heights, truth["objects"])

        def tops(doc):
            return [h for h in heights if any(c["type"] == "horizontal" and abs(c["height"] - h) < 0.04
                                              for c in doc["components"])]
        self.assertGreaterEqual(len(tops(d)), max(1, len(heights) - 1), d["components"])
        rc, out, err = run("extract", cloud, "--json", "-", "--follow-spacing", "false")
        fixed = json.loads(out)
        self.assertEqual(fixed["sampling"]["grid_scale"], 1.0)
        self.assertLess(len(tops(fixed)), len(tops(d)))

    def test_bad_parameters_and_no_floor(self):
        for args in (["--bin-size", "0"], ["--leg-max-extent", "x"]):
            rc, _, err = run("extract", real("office1.pcd"), *args)
            self.assertEqual(rc, 2, args)
            self.assertIn(args[0], err)
        rc, _, err = run("extract", real("table_scene_mug_stereo_textured.pcd"), "--json", os.path.join(self.tmp, "m.json"))
        self.assertEqual(rc, 2)
        self.assertIn("no floor", err)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "m.json")))


class Model(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_model_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def build(self, name="office_chair"):
        out = os.path.join(self.tmp, name + ".fgm.json")
        rc, text, err = run("model", "build", real("region_growing_rgb_tutorial.pcd"), "--name", name,
                            "--class", "chair", "--out", out)
        return rc, text, err, out

    def test_build_show_and_schema(self):
        rc, text, err, out = self.build()
        self.assertEqual(rc, 0, err)
        self.assertTrue(os.path.exists(os.path.join(self.tmp, "office_chair.pcd")))
        rc, text, err = run("model", "show", out)
        self.assertEqual(rc, 0, err)
        self.assertIn("office_chair (chair)", text)
        self.assertIn("subgraphs", text)
        m = load_json(out)
        self.assertEqual(m["format"], "furnigraph-model")
        self.assertEqual(m["version"], 1)
        self.assertEqual(sum(1 for n in m["nodes"] if n["main"]), 1)
        self.assertIn("extraction", m["parameters"])
        import jsonschema  # Debian's python3-jsonschema (scripts/packages.txt)
        schema = load_json(os.path.join(DATA, "..", "..", "resources", "schema", "fgm-1.schema.json"))
        jsonschema.validate(m, schema)
        # Refuses to overwrite without --force, and the files are untouched.
        before = slurp(out)
        rc, _, err, _ = self.build()
        self.assertEqual(rc, 2)
        self.assertIn("--force", err)
        self.assertEqual(slurp(out), before)

    def test_broken_models_exit_2_with_the_json_path(self):
        rc, _, err, out = self.build()
        self.assertEqual(rc, 0, err)
        m = load_json(out)
        cases = {
            "notjson.fgm.json": (None, "not JSON"),
            "newer.fgm.json": (lambda d: d.update(version=7), "newer"),
            "area.fgm.json": (lambda d: d["nodes"][0]["features"].update(area="big"), "nodes[0].features.area: expected a number"),
            "dangling.fgm.json": (lambda d: d["edges"].append([0, 999]), "no node with id 999"),
            "dup.fgm.json": (lambda d: d["nodes"][1].update(id=d["nodes"][0]["id"]), "duplicate id"),
            "negweight.fgm.json": (lambda d: d["subgraphs"][0]["weights"].__setitem__(0, -1), "must not be negative"),
            "nan.fgm.json": (lambda d: d["nodes"][0]["center"].__setitem__(0, None), "nodes[0].center[0]: expected a number"),
        }
        for name, (edit, message) in cases.items():
            f = os.path.join(self.tmp, name)
            if edit is None:
                spit(f, "{ not json")
            else:
                d = json.loads(json.dumps(m))
                edit(d)
                spit(f, json.dumps(d))
            rc, _, err = run("model", "show", f)
            self.assertEqual(rc, 2, name)
            lines = err.strip().splitlines()
            self.assertEqual(len(lines), 1, err)
            self.assertIn(name, lines[0])
            self.assertIn(message, lines[0])
            # A library of only this broken file: detect names it and the problem, writes nothing.
            lib = os.path.join(self.tmp, "lib_" + name)
            os.makedirs(lib)
            shutil.copy(f, lib)
            js = os.path.join(self.tmp, "det_" + name + ".json")
            rc, _, err = run("detect", "--models", lib, "--json", js, real("five_people.pcd"))
            self.assertEqual(rc, 2, name)
            lines = err.strip().splitlines()
            self.assertEqual(len(lines), 1, err)
            self.assertIn(name, lines[0])
            self.assertIn(message, lines[0])
            self.assertFalse(os.path.exists(js))


class Simulate(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_sim_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_views_write_pcd_and_ground_truth_and_refuse_to_overwrite(self):
        out = os.path.join(self.tmp, "table")
        rc, text, err = run("simulate", "views", "--furniture", "dining_table", "--seed", "4", "--count", "4",
                            "--pose-error", "0.02", "--pose-error-deg", "1.5", "--out", out)
        self.assertEqual(rc, 0, err)
        self.assertEqual(sorted(os.listdir(out)), ["view_00.pcd", "view_01.pcd", "view_02.pcd", "view_03.pcd", "views.json"])
        gt = load_json(os.path.join(out, "views.json"))
        self.assertEqual(len(gt["views"]), 4)
        table = [o for o in gt["objects"] if o["kind"] == "furniture"][0]
        self.assertEqual(table["class"], "dining_table")
        self.assertTrue(0.72 <= table["main_height"] <= 0.78)
        self.assertEqual(sum(1 for p in table["parts"] if p["component"] == "leg"), 4)
        # The views are organized Kinect frames with a label (object id) field, level in the world frame.
        rc, text, err = run("info", os.path.join(out, "view_00.pcd"), "--json", "-")
        info = json.loads(text)
        self.assertEqual((info["width"], info["height"]), (640, 480))
        self.assertIn("label", info["fields"])
        self.assertTrue(info["level"]["level"])
        before = slurp(os.path.join(out, "view_00.pcd"), "rb")
        rc, _, err = run("simulate", "views", "--furniture", "dining_table", "--seed", "5", "--count", "4", "--out", out)
        self.assertEqual(rc, 2)
        self.assertIn("--force", err)
        self.assertEqual(slurp(os.path.join(out, "view_00.pcd"), "rb"), before, "nothing was overwritten")

    def test_same_seed_same_bytes(self):
        a, b = os.path.join(self.tmp, "a"), os.path.join(self.tmp, "b")
        for d in (a, b):
            rc, _, err = run("simulate", "scenes", "--count", "2", "--seed", "8", "--out", d)
            self.assertEqual(rc, 0, err)
        for name in ("scene_000.pcd", "scene_001.pcd", "scene_000.json"):
            self.assertEqual(slurp(os.path.join(a, name), "rb"), slurp(os.path.join(b, name), "rb"), name)
        gt = load_json(os.path.join(a, "scene_001.json"))
        self.assertEqual(gt["file"], "scene_001.pcd")
        for o in gt["objects"]:
            self.assertIn("pixels", o)
            self.assertEqual(len(o["size"]), 3)

    def test_bad_simulate_arguments(self):
        for args in (["views", "--furniture", "piano", "--out", self.tmp],
                     ["views", "--furniture", "chair", "--count", "0", "--out", self.tmp],
                     ["scenes", "--count", "2", "--min-objects", "4", "--max-objects", "2", "--out", self.tmp],
                     ["views", "--furniture", "chair", "--meshes", "/no/such/dir", "--parametric", "false", "--out", self.tmp]):
            rc, _, err = run("simulate", *args)
            self.assertEqual(rc, 2, args)
            self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertEqual(os.listdir(self.tmp), [])


class Author(unittest.TestCase):
    """author and register on simulated views (the contract's own case: a chair, seed 3)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fg_author_")
        cls.sim = os.path.join(cls.tmp, "sim")
        rc, _, err = run("simulate", "views", "--furniture", "chair", "--seed", "3", "--pose-error", "0.02",
                         "--pose-error-deg", "1.5", "--out", cls.sim)
        assert rc == 0, err
        cls.views = sorted(os.path.join(cls.sim, f) for f in os.listdir(cls.sim) if f.endswith(".pcd"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_author_writes_a_valid_model_with_report_and_refuses_to_overwrite(self):
        d = os.path.join(self.tmp, "models")
        os.makedirs(d)
        out, rep = os.path.join(d, "chair_c.fgm.json"), os.path.join(self.tmp, "report.json")
        rc, text, err = run("author", "--name", "chair_c", "--class", "chair", "--out", out, "--report", rep, *self.views)
        self.assertEqual(rc, 0, err)
        self.assertIn("8 of 8 views registered", text)
        m = load_json(out)
        import jsonschema
        jsonschema.validate(m, load_json(os.path.join(DATA, "..", "..", "resources", "schema", "fgm-1.schema.json")))
        self.assertEqual(m["class"], "chair")
        self.assertTrue(os.path.exists(os.path.join(d, "chair_c.pcd")))
        types = sorted(n["type"] for n in m["nodes"])
        self.assertEqual(types.count("horizontal"), 1, types)
        self.assertGreaterEqual(types.count("vertical"), 1, types)
        self.assertGreaterEqual(types.count("leg"), 3, types)
        self.assertEqual(len(m["provenance"]["sources"]), 8)
        self.assertEqual(m["provenance"]["sources"][0]["registration"]["verdict"], "accepted")
        # Sources relative to the model file, as its cloud is.
        self.assertEqual(m["provenance"]["sources"][0]["file"],
                         os.path.relpath(self.views[0], d).replace(os.sep, "/"))
        self.assertAlmostEqual(m["front"][1], -1.0, delta=0.1)  # facing the first view (in front of the chair)
        r = load_json(rep)
        self.assertEqual(len(r["views"]), 8)
        self.assertTrue(all(v["registration"]["verdict"] == "accepted" for v in r["views"]))
        self.assertTrue(any(u["measured"] for u in r["uncertainty"]))
        before = slurp(out)
        rc, _, err = run("author", "--name", "chair_c", "--class", "chair", "--out", out, *self.views)
        self.assertEqual(rc, 2)
        self.assertIn("--force", err)
        self.assertEqual(slurp(out), before)

    def test_the_authored_cloud_is_level_as_it_is_and_builds_the_same_model(self):
        # The merged cloud has no floor: a floor search would take a side of the chair for it. Its
        # file says it is level, and `model build` (one merged cloud) keeps it so.
        d = os.path.join(self.tmp, "rebuild")
        os.makedirs(d)
        out = os.path.join(d, "chair_r.fgm.json")
        rc, _, err = run("author", "--name", "chair_r", "--class", "chair", "--out", out, *self.views)
        self.assertEqual(rc, 0, err)
        cloud = os.path.join(d, "chair_r.pcd")
        rc, text, err = run("info", "--json", "-", cloud)
        self.assertEqual(rc, 0, err)
        info = json.loads(text)
        self.assertTrue(info["level"]["level"])
        self.assertTrue(info["level"]["marked"])
        again = os.path.join(self.tmp, "chair_b.fgm.json")
        rc, text, err = run("model", "build", cloud, "--name", "chair_b", "--class", "chair", "--out", again)
        self.assertEqual(rc, 0, err)
        self.assertIn("marked level", text + err)
        main = lambda m: next(n for n in m["nodes"] if n["main"])
        a, b = main(load_json(out)), main(load_json(again))
        self.assertAlmostEqual(a["features"]["height"], b["features"]["height"], delta=0.01)
        self.assertAlmostEqual(a["features"]["area"], b["features"]["area"], delta=0.1 * a["features"]["area"])

    def test_register_writes_the_merged_cloud(self):
        out = os.path.join(self.tmp, "merged.pcd")
        rc, text, err = run("register", "--out", out, *self.views[:4])
        self.assertEqual(rc, 0, err)
        rc, text, err = run("info", out, "--json", "-")
        self.assertGreater(json.loads(text)["points"], 10000)

    def test_bad_views_and_arguments_exit_2_and_leave_nothing(self):
        d = os.path.join(self.tmp, "bad")
        os.makedirs(d)
        for name in ("empty.pcd", "truncated.pcd"):
            f = os.path.join(d, name)
            spit(f, BAD[name])
            out = os.path.join(d, "x.fgm.json")
            rc, _, err = run("author", "--name", "x", "--class", "chair", "--out", out, self.views[0], f)
            Cli.assertBadInput(self, rc, err, name)
            rc, _, err = run("register", "--out", os.path.join(d, "m.pcd"), f, self.views[0])
            Cli.assertBadInput(self, rc, err, name)
        for args in (["--out", os.path.join(d, "x.json")], ["--out", os.path.join(d, "x.fgm.json"), "--roi", "1,1,1,0,0,0"]):
            rc, _, err = run("author", "--name", "x", "--class", "chair", *args, self.views[0])
            self.assertEqual(rc, 2, args)
            self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertEqual(sorted(os.listdir(d)), ["empty.pcd", "truncated.pcd"])


MODELS = None  # the shipped models (set in main)


class Detect(unittest.TestCase):
    """detect and evaluate against the shipped models, on simulated scenes (the contract's case: seed 5)."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fg_detect_")
        cls.sc = os.path.join(cls.tmp, "scenes")
        rc, _, err = run("simulate", "scenes", "--count", "3", "--seed", "5", "--out", cls.sc)
        assert rc == 0, err
        cls.scenes = sorted(os.path.join(cls.sc, f) for f in os.listdir(cls.sc) if f.endswith(".pcd"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_shipped_models_validate_against_the_schema(self):
        import jsonschema
        schema = load_json(os.path.join(MODELS, "..", "resources", "schema", "fgm-1.schema.json"))
        files = sorted(f for f in os.listdir(MODELS) if f.endswith(".fgm.json"))
        classes = set()
        for f in files:
            m = load_json(os.path.join(MODELS, f))
            jsonschema.validate(m, schema)
            self.assertTrue(os.path.exists(os.path.join(MODELS, m["cloud"])), f)
            classes.add(m["class"])
        self.assertEqual(classes, {"dining_table", "chair", "couch", "center_table", "bed", "chest_of_drawers"})

    def test_detect_json_explain_and_refuse_to_overwrite(self):
        out = os.path.join(self.tmp, "det.json")
        rc, text, err = run("detect", "--models", MODELS, "--json", out, "--explain", *self.scenes)
        self.assertEqual(rc, 0, err)
        self.assertIn("Table 6.1", text)
        self.assertIn("Table 6.2", text)
        self.assertIn("Scene graphs", text)
        doc = load_json(out)
        self.assertEqual([s["file"] for s in doc["scenes"]], self.scenes)
        found = 0
        for s in doc["scenes"]:
            self.assertGreaterEqual(s["time_ms"], 0)
            ids = {c["id"] for c in s["components"]}
            for g in s["graphs"]:
                self.assertIn(g["main"], ids)
                # What lies on the H (a book on a table) is in no comparison: apart from its parts.
                self.assertTrue(set(g["resting"]) <= ids and not set(g["resting"]) & set(g["components"]), g)
                self.assertTrue(g["secondary_to"] is None or g["secondary_to"] in ids)
                self.assertEqual(len(g["models"]), len(doc["models"]))
                for m in g["models"]:
                    self.assertTrue(0 <= m["main_similarity"]["s"] <= 1)
                    self.assertEqual(m["candidate"], m["main_similarity"]["s"] >= 0.7)
            for d in s["detections"]:
                found += 1
                self.assertGreaterEqual(d["score"], 0.5)
                self.assertEqual(len(d["center"]), 3)
                self.assertTrue(all(v >= 0 for v in d["size"]))
                self.assertIn(d["main_component"], ids)
                self.assertEqual(d["components"][0], d["main_component"])
        self.assertGreater(found, 0)
        before = slurp(out)
        rc, _, err = run("detect", "--models", MODELS, "--json", out, self.scenes[0])
        self.assertEqual(rc, 2)
        self.assertIn("--force", err)
        self.assertEqual(slurp(out), before)
        # Raising the detection threshold to 1 leaves no detections; the same scene, same components.
        rc, text, err = run("detect", "--models", MODELS, "--json", "-", "--detection-threshold", "1", self.scenes[0])
        self.assertEqual(rc, 0, err)
        strict = json.loads(text)["scenes"][0]
        self.assertEqual(strict["detections"], [])
        self.assertEqual(strict["components"], doc["scenes"][0]["components"])

    def test_verify_poses_each_detection_and_gives_its_front(self):
        rc, text, err = run("detect", "--models", MODELS, "--json", "-", "--verify", "true", *self.scenes)
        self.assertEqual(rc, 0, err)
        doc = json.loads(text)
        verified = 0
        for s in doc["scenes"]:
            self.assertGreaterEqual(s["timings_ms"]["verify"], 0)
            for d in s["detections"]:
                v = d["verification"]
                self.assertIsNotNone(v, d)
                verified += 1
                self.assertAlmostEqual(math.hypot(*v["front"]), 1.0, places=4)
                # The box in the piece's frame: its front faces (sin yaw, -cos yaw).
                self.assertAlmostEqual(d["front"][0], math.sin(d["yaw"]), places=4)
                self.assertAlmostEqual(d["front"][1], -math.cos(d["yaw"]), places=4)
                self.assertEqual(v["visible"], v["explained"] + v["seen_through"] + v["hidden"] + v["no_return"])
                self.assertGreater(v["explained"], 0)
                self.assertLessEqual(d["decision"], d["score"] + 1e-6)
                self.assertGreaterEqual(d["decision"], 0.5)
        self.assertGreater(verified, 0)
        # The table says what the decision rests on, the intruding points too.
        rc, text, err = run("detect", "--models", MODELS, "--verify", "true", *self.scenes)
        self.assertEqual(rc, 0, err)
        self.assertEqual(text.count("verified: decision"), verified, text)
        self.assertEqual(text.count("scene points inside it intrude"), verified, text)
        # Without --verify nothing is verified, and the decision is the graph score.
        rc, text, err = run("detect", "--models", MODELS, "--json", "-", self.scenes[0])
        for d in json.loads(text)["scenes"][0]["detections"]:
            self.assertIsNone(d["verification"])
            self.assertIsNone(d["front"])
            self.assertEqual(d["decision"], d["score"])
        # evaluate --verify measures the front's error against the ground truth's.
        out = os.path.join(self.tmp, "verified.json")
        rc, text, err = run("evaluate", "--models", MODELS, "--verify", "true", "--json", out, "--force", self.sc)
        self.assertEqual(rc, 0, err)
        front = load_json(out)["pose_error_median"]["front"]
        self.assertIsInstance(front, dict, front)
        self.assertTrue(0 <= front["within_20_deg"] <= 1 and 0 <= front["median_deg"] <= 180, front)
        self.assertIn("within 20 deg", text)
        # A model whose merged cloud is missing still detects, unverified, with a warning.
        lib = os.path.join(self.tmp, "noclouds")
        os.makedirs(lib)
        shutil.copy(os.path.join(MODELS, "chair.fgm.json"), lib)
        rc, text, err = run("detect", "--models", lib, "--json", "-", "--verify", "true", self.scenes[0])
        self.assertEqual(rc, 0, err)
        self.assertIn("warning", err)
        self.assertIn("not verified", err)
        self.assertEqual(len(err.strip().splitlines()), 1, err)

    def test_a_fused_scan_with_a_viewpoint_is_verified_from_it(self):
        # A room scan fused from several views, unorganized: with its VIEWPOINT its sensor is known and
        # its detections are verified (and get a front); the same scan in a world frame has no rays to
        # verify with: its models are fitted to its points (a pose, a front, what intrudes).
        docs = {}
        for vp in ("1", "0"):
            d = os.path.join(self.tmp, "fused" + vp)
            rc, _, err = run("simulate", "scenes", "--count", "1", "--seed", "4", "--fused", "1", "--density-min",
                             "2000", "--density-max", "2000", "--viewpoint", vp, "--out", d)
            self.assertEqual(rc, 0, err)
            self.assertFalse(load_json(os.path.join(d, "scene_000.json"))["cloud"]["organized"])
            rc, text, err = run("detect", "--models", MODELS, "--json", "-", "--verify", "true",
                                os.path.join(d, "scene_000.pcd"))
            self.assertEqual(rc, 0, err)
            docs[vp] = json.loads(text)["scenes"][0]["detections"]
            self.assertTrue(docs[vp], vp)
        for d in docs["1"]:
            v = d["verification"]
            self.assertIsNotNone(v, d)
            self.assertGreater(v["visible"], 0)  # explained, or hidden from the VIEWPOINT's view (another view saw it)
            self.assertAlmostEqual(math.hypot(*d["front"]), 1.0, places=4)
        self.assertTrue(any(d["verification"]["explained"] > 0 for d in docs["1"]), docs["1"])
        for d in docs["1"]:
            self.assertTrue(d["verification"]["sensor"], d)
        for d in docs["0"]:
            v = d["verification"]
            self.assertFalse(v["sensor"], d)
            self.assertEqual(v["seen_through"] + v["hidden"], 0, d)  # no ray is known
            self.assertGreater(v["explained"], 0, d)
            self.assertAlmostEqual(math.hypot(*d["front"]), 1.0, places=4)
        # The same scan, the same pieces: the fit finds the axes the verification found. Their
        # sense may differ: with no ray, a piece shaped alike front and back (a chest's box) may
        # be fitted turned half round (docs/DETECTION.md "Without a sensor").
        fronts = {(d["model"], d["main_component"]): d["front"] for d in docs["1"]}
        for d in docs["0"]:
            f = fronts.get((d["model"], d["main_component"]))
            if f:
                self.assertGreater(abs(f[0] * d["front"][0] + f[1] * d["front"][1]), math.cos(math.radians(20)), d)
        self.assertTrue(any((d["model"], d["main_component"]) in fronts for d in docs["0"]))

    def test_bad_scenes_and_libraries_exit_2_and_leave_nothing(self):
        d = os.path.join(self.tmp, "bad")
        os.makedirs(d)
        out = os.path.join(d, "out.json")
        for name in ("empty.pcd", "truncated.pcd", "all_nan.pcd"):
            f = os.path.join(d, name)
            spit(f, BAD[name])
            # A bad scene after a good one: nothing is written.
            rc, _, err = run("detect", "--models", MODELS, "--json", out, self.scenes[0], f)
            Cli.assertBadInput(self, rc, err, name)
            self.assertFalse(os.path.exists(out))
        rc, _, err = run("detect", "--models", d, "--json", out, self.scenes[0])  # no model files
        Cli.assertBadInput(self, rc, err, "bad")
        rc, _, err = run("detect", "--models", os.path.join(d, "nowhere"), self.scenes[0])
        Cli.assertBadInput(self, rc, err, "nowhere")
        # A broken model file is reported and skipped; the others are used.
        lib = os.path.join(self.tmp, "lib")
        os.makedirs(lib)
        shutil.copy(os.path.join(MODELS, "chair.fgm.json"), lib)
        spit(os.path.join(lib, "broken.fgm.json"), "{ not json")
        rc, text, err = run("detect", "--models", lib, "--json", os.path.join(self.tmp, "lib.json"), self.scenes[0])
        self.assertEqual(rc, 0, err)
        self.assertIn("broken.fgm.json", err)
        self.assertIn("1 models", text)
        self.assertFalse(os.path.exists(out))

    def test_real_clouds_run_and_the_people_are_no_furniture(self):
        for name in ("office1.pcd", "region_growing_rgb_tutorial.pcd", "five_people.pcd", "tum/TUM_depth.png"):
            rc, text, err = run("detect", "--models", MODELS, "--json", "-", real(name))
            self.assertEqual(rc, 0, f"{name}: {err}")
            detected = json.loads(text)
            self.assertEqual(nan_free(detected), [], name)
            scene = detected["scenes"][0]
            rc, text, err = run("extract", real(name), "--json", "-")
            self.assertEqual(rc, 0, f"{name}: {err}")
            self.assertEqual(nan_free(json.loads(text)), [], name)
            rc, text, err = run("detect", "--models", MODELS, "--json", "-", "--verify", "true", real(name))
            self.assertEqual(rc, 0, f"{name}: {err}")
            self.assertEqual(nan_free(json.loads(text)), [], name + " (verified)")
            if name == "five_people.pcd":
                self.assertEqual(scene["detections"], [], "five people are no furniture")
            if name == "office1.pcd":
                # Its office chair, at the left of the image (docs/DETECTION.md).
                chairs = [d for d in scene["detections"] if d["class"] == "chair"]
                self.assertEqual(len(chairs), 1, scene["detections"])
                self.assertLess(abs(chairs[0]["center"][0] + 0.93) + abs(chairs[0]["center"][1] - 2.38), 0.3, chairs)

    def test_evaluate_prints_precision_recall_and_confusion(self):
        out = os.path.join(self.tmp, "eval.json")
        rc, text, err = run("evaluate", "--models", MODELS, "--json", out, self.sc)
        self.assertEqual(rc, 0, err)
        for word in ("precision", "recall", "F1", "Confusion", "median"):
            self.assertIn(word, text)
        doc = load_json(out)
        self.assertEqual(len(doc["scenes"]), 3)
        o = doc["overall"]
        tp = sum(1 for s in doc["scenes"] for d in s["detections"] if d["verdict"] == "true_positive")
        fp = sum(1 for s in doc["scenes"] for d in s["detections"] if d["verdict"] == "false_positive")
        self.assertEqual((o["tp"], o["fp"]), (tp, fp))
        self.assertEqual(o["fn"], sum(len(s["missed"]) for s in doc["scenes"]))
        self.assertTrue(0 <= o["f1"] <= 1)
        self.assertEqual(set(doc["classes"]), {"dining_table", "chair", "couch", "center_table", "bed", "chest_of_drawers"})
        # Every expected piece in one bin of how much of its top it showed; found ones are the TPs.
        bins = doc["recall_by_top_share"]
        self.assertEqual([(b["from"], b["to"]) for b in bins], [(0, 0.1), (0.1, 0.25), (0.25, 0.5), (0.5, 1)])
        self.assertEqual(sum(b["found"] for b in bins), o["tp"])
        self.assertEqual(sum(b["expected"] for b in bins), o["tp"] + o["fn"])
        self.assertIn("Recall by how much of its top", text)
        for s in doc["scenes"]:
            for piece in s["furniture"]:
                self.assertTrue(0 <= piece["top_share"] <= 1, piece)
                self.assertGreaterEqual(piece["returns"], piece["top_returns"])
                self.assertTrue(piece["expected"] or not piece["missed"], piece)
            # Each piece by its id: the misses are the pieces marked missed, even with shared names.
            self.assertEqual(len({p["id"] for p in s["furniture"]}), len(s["furniture"]))
            self.assertEqual(sum(p["missed"] for p in s["furniture"]), len(s["missed"]))
        rc, _, err = run("evaluate", "--models", MODELS, os.path.join(self.tmp, "nowhere"))
        Cli.assertBadInput(self, rc, err, "nowhere")

    def test_the_issues_goal_holds_on_forty_scenes_with_distractors(self):
        # Issue 6: on >= 40 simulated scenes with occlusion, partial views and distractors, F1 >= 0.90
        # overall and >= 0.80 for every class (docs/DETECTION.md "Own simulated sets": sets A and C).
        for seed in ("1000", "3000"):
            d = os.path.join(self.tmp, "goal_" + seed)
            rc, _, err = run("-q", "simulate", "scenes", "--count", "40", "--seed", seed, "--out", d)
            self.assertEqual(rc, 0, err)
            out = os.path.join(self.tmp, "goal_" + seed + ".json")
            rc, _, err = run("-q", "evaluate", "--models", MODELS, "--json", out, d)
            self.assertEqual(rc, 0, err)
            doc = load_json(out)
            self.assertEqual(len(doc["scenes"]), 40)
            self.assertTrue(any(o["kind"] == "distractor" for f in os.listdir(d) if f.endswith(".json")
                                for o in load_json(os.path.join(d, f))["objects"]), "no distractors")
            self.assertGreaterEqual(doc["overall"]["f1"], 0.90, (seed, doc["overall"]))
            for cls, c in doc["classes"].items():
                if c["tp"] + c["fn"] > 0:
                    self.assertGreaterEqual(c["f1"], 0.80 - 1e-9, (seed, cls, c))


if __name__ == "__main__":
    CLI, DATA = sys.argv[1], sys.argv[2]
    MODELS = os.path.join(DATA, "..", "..", "models")
    unittest.main(argv=[sys.argv[0], "-v"])
