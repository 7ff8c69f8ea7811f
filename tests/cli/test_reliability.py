#!/usr/bin/env python3
"""The attacks of docs/RELIABILITY.md "Attacks the tests keep", each kept as a test: text that is not UTF-8
or holds control bytes, signals during a run, two runs racing for one output, outputs that are devices,
FIFOs, symbolic links or inputs, long names, a full standard output, parameters at their bounds, the
point limit's extremes, the output of `level` given to register, models with thousands of nodes.
Run by CTest: test_reliability.py CLI DATA_DIR MODELS_DIR"""
import json, os, shutil, signal, stat, subprocess, sys, tempfile, time, unittest

CLI = DATA = MODELS = None


def run(*args, timeout=300, stdout=subprocess.PIPE):
    p = subprocess.run([CLI, *args], stdout=stdout, stderr=subprocess.PIPE, timeout=timeout)
    out = p.stdout.decode("utf-8") if p.stdout is not None else ""
    return p.returncode, out, p.stderr.decode("utf-8")  # every message must be valid UTF-8


def slurp(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


def spit(path, data):
    with open(path, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)


def one_line(test, err, *words):
    test.assertEqual(err.count("\n"), 1, err)
    test.assertTrue(err.startswith("furnigraph-cli: "), err)
    for w in words:
        test.assertIn(w, err)
    test.assertFalse(any(ord(c) < 0x20 and c != "\n" or ord(c) == 0x7F for c in err), repr(err))


def leftovers(folder):
    return sorted(f for f in os.listdir(folder) if ".tmp" in f)


class Reliability(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.base = tempfile.mkdtemp(prefix="fg_rel_")
        cls.views_dir = os.path.join(cls.base, "views")
        rc, _, err = run("simulate", "views", "--furniture", "chair", "--count", "4", "--seed", "2",
                         "--out", cls.views_dir)
        assert rc == 0, err
        cls.views = sorted(os.path.join(cls.views_dir, f) for f in os.listdir(cls.views_dir) if f.endswith(".pcd"))
        cls.chair = os.path.join(MODELS, "chair.fgm.json")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.base, ignore_errors=True)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_rel_case_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    # 4: text that is not UTF-8 -------------------------------------------------------------------------
    def test_a_file_name_that_is_not_utf8_is_described_not_a_crash(self):
        name = os.fsencode(self.path("bad")) + b"\xff.pcd"
        shutil.copy(self.views[0], name)
        p = subprocess.run([CLI, "info", name, "--json", "-"], capture_output=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        doc = json.loads(p.stdout.decode("utf-8"))
        self.assertTrue(doc["file"].endswith("bad\\xFF.pcd"), doc["file"])

    def test_a_field_name_that_is_not_utf8(self):
        data = slurp(self.views[0], "rb")
        bad = data.replace(b"FIELDS x y z rgb", b"FIELDS x y z \xffrgb", 1)
        self.assertNotEqual(bad, data)
        spit(self.path("f.pcd"), bad)
        p = subprocess.run([CLI, "info", self.path("f.pcd"), "--json", "-"], capture_output=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("\\xFFrgb", json.loads(p.stdout.decode("utf-8"))["fields"])

    def test_name_and_class_that_are_not_utf8_are_refused_before_any_work(self):
        for flag in ("--name", "--class"):
            args = {"--name": "chair", "--class": "chair"}
            args[flag] = b"ch\xffair"
            t0 = time.time()
            p = subprocess.run([CLI, "author", "--name", args["--name"], "--class", args["--class"],
                                "--out", self.path("m.fgm.json"), *self.views], capture_output=True)
            self.assertEqual(p.returncode, 2, p.stderr)
            one_line(self, p.stderr.decode("utf-8"), flag)
            self.assertLess(time.time() - t0, 5)
            self.assertEqual(os.listdir(self.tmp), [])

    # 16: control bytes never reach the terminal ---------------------------------------------------------
    def test_a_newline_in_a_file_name_stays_inside_the_one_line(self):
        rc, _, err = run("model", "show", self.path("a\nwrote b.fgm.json"))
        self.assertEqual(rc, 2)
        one_line(self, err, "\\x0Awrote b.fgm.json")

    # 6: signals -----------------------------------------------------------------------------------------
    def interrupt(self, args, sig, after, made):
        p = subprocess.Popen([CLI, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(after)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        return p.returncode, err.decode("utf-8")

    def test_a_signal_during_simulate_removes_its_new_folder_and_temporaries(self):
        out = self.path("scenes")
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
            rc, err = self.interrupt(["simulate", "scenes", "--count", "400", "--out", out], sig, 1.5, out)
            self.assertEqual(rc, 130, err)
            one_line(self, err, "cancelled")
            if "already in place" in err:  # the signal came after the commit: every scene is there
                self.assertEqual(leftovers(self.tmp), [])
                self.assertTrue(os.path.exists(os.path.join(out, "scene_399.pcd")), os.listdir(out))
                shutil.rmtree(out)
                continue
            self.assertFalse(os.path.exists(out), os.listdir(out) if os.path.exists(out) else "")
            self.assertEqual(os.listdir(self.tmp), [])

    def test_a_signal_during_extract_removes_points_out_and_keeps_an_old_output(self):
        out = self.path("parts")
        keep = self.path("old.json")
        spit(keep, "old")
        big = self.path("big.pcd")
        rc, _, err = run("simulate", "views", "--furniture", "dining_table", "--count", "1", "--width", "2048",
                         "--height", "2048", "--out", self.path("s"))
        self.assertEqual(rc, 0, err)
        shutil.move(os.path.join(self.path("s"), "view_00.pcd"), big)
        shutil.rmtree(self.path("s"))
        interrupted = 0
        for after in (0.3, 0.8, 1.5, 3.0):
            rc, err = self.interrupt(["extract", big, "--points-out", out, "--json", keep, "--force"],
                                     signal.SIGTERM, after, out)
            if rc == 0:
                continue  # finished before the signal: nothing to check
            if rc == -signal.SIGTERM:  # before the handler was installed (a slow start): nothing made yet
                self.assertFalse(os.path.exists(out))
                continue
            self.assertEqual(rc, 130, err)
            self.assertEqual(leftovers(self.tmp), [])
            if "already in place" in err:  # after the commit: every output complete, the old JSON replaced
                one_line(self, err, "cancelled")
                self.assertNotEqual(slurp(keep), "old")
                self.assertGreater(len(os.listdir(out)), 0)
                shutil.rmtree(out)
                spit(keep, "old")
                continue
            interrupted += 1
            one_line(self, err, "nothing was written")
            self.assertFalse(os.path.exists(out))
            self.assertEqual(slurp(keep), "old")
        self.assertGreater(interrupted, 0, "extract always finished before the signal")

    # 7: two runs racing for one output ------------------------------------------------------------------
    def test_two_runs_never_both_write_one_output(self):
        for trial in range(6):
            target = self.path("r%d.pcd" % trial)
            ps = [subprocess.Popen([CLI, "level", v, "--out", target], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE) for v in self.views[:2]]
            results = [(p.wait(timeout=120), p.communicate()[1].decode()) for p in ps]
            codes = sorted(rc for rc, _ in results)
            self.assertEqual(codes, [0, 2], results)
            loser = [err for rc, err in results if rc == 2][0]
            one_line(self, loser, target)
            self.assertTrue("already exists" in loser or "while this command ran" in loser, loser)
        self.assertEqual(leftovers(self.tmp), [])

    # 9: a standard output that cannot be written --------------------------------------------------------
    def test_a_full_standard_output_is_exit_3(self):
        with open("/dev/full", "w") as full:
            for args in (["info", self.views[0], "--json", "-"], ["model", "show", self.chair],
                         ["detect", "--models", MODELS, self.views[0], "--json", "-"]):
                p = subprocess.run([CLI, *args], stdout=full, stderr=subprocess.PIPE)
                self.assertEqual(p.returncode, 3, (args, p.stderr))
                one_line(self, p.stderr.decode(), "standard output", "cannot write")

    # 10: devices, FIFOs, symbolic links, permissions ----------------------------------------------------
    def test_outputs_that_are_not_regular_files(self):
        fifo = self.path("out.pcd")
        os.mkfifo(fifo)
        rc, _, err = run("level", self.views[0], "--out", fifo, "--force")
        self.assertEqual(rc, 2)
        one_line(self, err, "not a regular file")
        self.assertTrue(stat.S_ISFIFO(os.lstat(fifo).st_mode))
        rc, _, err = run("info", self.views[0], "--json", "/dev/null", "--force")
        self.assertEqual(rc, 2)
        one_line(self, err, "/dev/null", "not a regular file")
        link = self.path("dangling.json")
        os.symlink(self.path("nowhere.json"), link)
        rc, _, err = run("info", self.views[0], "--json", link)
        self.assertEqual(rc, 2)
        one_line(self, err, "already exists")
        rc, _, err = run("info", self.views[0], "--json", link, "--force")
        self.assertEqual(rc, 2)
        one_line(self, err, "symbolic link to nothing")
        self.assertFalse(os.path.exists(self.path("nowhere.json")))

    def test_a_replaced_file_keeps_its_mode(self):
        out = self.path("lv.pcd")
        spit(out, "old")
        os.chmod(out, 0o600)
        rc, _, err = run("level", self.views[0], "--out", out, "--force")
        self.assertEqual(rc, 0, err)
        self.assertEqual(stat.S_IMODE(os.stat(out).st_mode), 0o600)

    # 11: long names -------------------------------------------------------------------------------------
    def test_an_output_name_of_255_bytes(self):
        for n in (245, 250, 255):
            out = self.path("x" * (n - 4) + ".pcd")
            rc, _, err = run("level", self.views[0], "--out", out)
            self.assertEqual(rc, 0, err)
            self.assertTrue(os.path.exists(out))
        self.assertEqual(leftovers(self.tmp), [])

    # 12, 13: parameters at their bounds, the point limit's extremes -------------------------------------
    def test_documented_bounds_are_accepted(self):
        for flag, value in (("--bin-size", "0.2"), ("--bin-size", "0.002")):
            rc, _, err = run("extract", self.views[0], flag, value, "--json", self.path("e.json"), "--force")
            self.assertNotIn("out of range", err)
            self.assertEqual(rc, 0, err)

    def test_max_points_out_of_its_range_is_a_usage_error(self):
        for v in ("-1", "0", str(2 ** 56), str(2 ** 64)):
            rc, _, err = run("info", self.views[0], "--max-points", v)
            self.assertEqual(rc, 2, (v, err))
            one_line(self, err, "--max-points")
        rc, _, err = run("info", self.views[0], "--max-points", "1000000000000")
        self.assertEqual(rc, 0, err)

    # 15: what `level` wrote is level for every command ---------------------------------------------------
    def test_register_and_author_take_the_output_of_level(self):
        levelled = []
        for k, v in enumerate(self.views):
            out = self.path("lv%d.pcd" % k)
            rc, _, err = run("level", v, "--out", out)
            self.assertEqual(rc, 0, err)
            levelled.append(out)
            rc, _, err = run("register", "--out", self.path("m%d.pcd" % k), out)
            self.assertEqual(rc, 0, (v, err))
        rc, _, err = run("author", "--name", "chair", "--class", "chair", "--out", self.path("chair.fgm.json"),
                         *levelled)
        self.assertEqual(rc, 0, err)

    # 17: an output is never an input --------------------------------------------------------------------
    def test_an_input_is_never_replaced_by_an_output(self):
        views = self.path("views")
        shutil.copytree(self.views_dir, views)
        first = os.path.join(views, "view_00.pcd")
        before = slurp(first, "rb")
        files = sorted(os.path.join(views, f) for f in os.listdir(views) if f.endswith(".pcd"))
        rc, _, err = run("author", "--name", "view_00", "--class", "chair", "--out",
                         os.path.join(views, "view_00.fgm.json"), "--force", *files)
        self.assertEqual(rc, 2)
        one_line(self, err, "view_00.pcd", "is an input")
        rc, _, err = run("level", first, "--out", first, "--force")
        self.assertEqual(rc, 2)
        one_line(self, err, "is an input")
        self.assertEqual(slurp(first, "rb"), before)
        self.assertFalse(os.path.exists(os.path.join(views, "view_00.fgm.json")))

    # 5: a model of thousands of nodes --------------------------------------------------------------------
    def test_a_model_of_5000_nodes_is_refused_at_once_and_detection_goes_on(self):
        m = json.loads(slurp(self.chair))
        leg = [n for n in m["nodes"] if n["type"] == "leg"][0]
        top = max(n["id"] for n in m["nodes"])
        m["nodes"] += [dict(leg, id=top + 1 + k, main=False) for k in range(5000)]
        for s in m["subgraphs"]:
            s["nodes"] = [n["id"] for n in m["nodes"]]
            s["weights"] = [0.001] * len(m["nodes"])
        lib = self.path("lib")
        os.mkdir(lib)
        spit(os.path.join(lib, "big.fgm.json"), json.dumps(m))
        shutil.copy(self.chair, lib)
        t0 = time.time()
        rc, out, err = run("detect", "--models", lib, self.views[0])
        self.assertEqual(rc, 0, err)
        self.assertIn("big.fgm.json", err)
        self.assertIn("more than the 256", err)
        self.assertLess(time.time() - t0, 30)


if __name__ == "__main__":
    CLI, DATA, MODELS = sys.argv[1], sys.argv[2], sys.argv[3]
    unittest.main(argv=sys.argv[:1])
