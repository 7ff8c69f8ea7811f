#!/usr/bin/env python3
"""The bad-input corpus (tests/data/bad/MANIFEST.json) through every furnigraph-cli command that reads that
kind of file: exit code 2, one line on stderr naming the file and the problem, no output left behind, no
temporary file left behind. Also: a file without read permission, a failed write (read-only folder, a full
disk simulated with RLIMIT_FSIZE) that leaves the previous file intact, and the 20-million-point limit.
Run by CTest: test_bad_corpus.py CLI DATA_DIR MODELS_DIR (docs/RELIABILITY.md lists every case)."""
import concurrent.futures, json, os, resource, shutil, signal, stat, subprocess, sys, tempfile, unittest

CLI = DATA = MODELS = None
# Under AddressSanitizer (scripts/test --asan sets ASAN_OPTIONS) a process reserves terabytes of address
# space and its resident memory is inflated by the shadow: the memory tests measure the real build only.
SANITIZED = "ASAN_OPTIONS" in os.environ


def run(*args, timeout=300, preexec=None, user=None):
    cmd = [CLI, *args]
    if user is not None:
        cmd = ["setpriv", "--reuid=%d" % user, "--regid=%d" % user, "--clear-groups", *cmd]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, preexec_fn=preexec)
    return p.returncode, p.stdout, p.stderr


def strict_json(text):
    """JSON with NaN or Infinity is an error (Python's json accepts them by default)."""
    def refuse(c):
        raise ValueError("non-finite number %s in the output" % c)
    return json.loads(text, parse_constant=refuse)


class Corpus(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(os.path.join(DATA, "bad", "MANIFEST.json")) as f:
            cls.cases = json.load(f)
        cls.good = tempfile.mkdtemp(prefix="fg_good_")
        os.chmod(cls.good, 0o755)  # the permission tests run the CLI as nobody
        rc, _, err = run("simulate", "views", "--furniture", "chair", "--count", "2", "--seed", "3",
                         "--out", os.path.join(cls.good, "views"))
        assert rc == 0, err
        cls.views = sorted(os.path.join(cls.good, "views", f) for f in os.listdir(os.path.join(cls.good, "views"))
                           if f.endswith(".pcd"))
        rc, _, err = run("simulate", "scenes", "--count", "1", "--seed", "5", "--out", os.path.join(cls.good, "scenes"))
        assert rc == 0, err
        sc = os.path.join(cls.good, "scenes")
        cls.scene = os.path.join(sc, sorted(f for f in os.listdir(sc) if f.endswith(".pcd"))[0])
        cls.truth = cls.scene[:-4] + ".json"

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.good, ignore_errors=True)

    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="fg_bad_")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def check_refused(self, work, args, name, expect, outputs=()):
        """"" when `args` is refused as bad input should be, else what went wrong."""
        before = set(os.listdir(work))
        rc, out, err = run(*args)
        lines = [l for l in err.strip().splitlines() if l.strip()]
        what = "%s on %s" % (args[0] if args[0] != "model" else "model show", name)
        if rc != 2:
            return "%s: exit %d, stderr %r" % (what, rc, err)
        if len(lines) != 1:
            return "%s: stderr must be one line, got %r" % (what, lines)
        if os.path.basename(name) not in lines[0] or expect not in lines[0]:
            return "%s: %r does not name the file and say %r" % (what, lines[0], expect)
        for o in outputs:
            if os.path.exists(o):
                return "%s: %s left behind" % (what, o)
        if set(os.listdir(work)) != before:
            return "%s: files left behind: %s" % (what, sorted(set(os.listdir(work)) - before))
        return ""

    def each_case(self, kind, check):
        """Runs check(case, work folder) -> [problems] for every case of `kind`, three at a time."""
        cases = [c for c in self.cases if c["kind"] == kind]

        def one(c):
            work = tempfile.mkdtemp(prefix="case_", dir=self.tmp)
            try:
                return [p for p in check(c, work) if p]
            finally:
                shutil.rmtree(work, ignore_errors=True)

        with concurrent.futures.ThreadPoolExecutor(max_workers=3) as pool:
            problems = [p for ps in pool.map(one, cases) for p in ps]
        self.assertEqual(problems, [])
        return len(cases)

    def cloud_case(self, c, work):
        f = os.path.join(DATA, "bad", c["file"])
        name, expect = os.path.basename(c["file"]), c["expect"]
        js, out, model = (os.path.join(work, n) for n in ("out.json", "out.pcd", "out.fgm.json"))
        refused = self.check_refused
        problems = []
        if "info" in c.get("accepted_by", []):
            rc, text, err = run("info", f, "--json", "-")
            if rc != 0 or strict_json(text)["level"]["floor_found"]:
                problems.append("info on %s: exit %d, %s" % (name, rc, err))
        else:
            problems.append(refused(work, ["info", f, "--json", js], name, expect, [js]))
        problems.append(refused(work, ["level", f, "--out", out, "--json", js], name, expect, [out, js]))
        pts = os.path.join(work, "pts")
        problems.append(refused(work, ["extract", f, "--json", js, "--points-out", pts], name, expect, [js, pts]))
        for views in ([f], [self.views[0], f]):
            problems.append(refused(work, ["author", "--name", "x", "--class", "chair", "--out", model, "--report", js,
                                           *views], name, expect, [model, js, os.path.join(work, "x.pcd")]))
            problems.append(refused(work, ["register", "--out", out, *views], name, expect, [out]))
        for scenes in ([f], [self.scene, f]):
            problems.append(refused(work, ["detect", "--models", MODELS, "--json", js, *scenes], name, expect, [js]))
        if name.endswith(".pcd") and os.path.isfile(f):
            # evaluate reads scene_*.pcd with its ground truth; the bad cloud as the second of two scenes.
            sc = os.path.join(work, "scenes")
            os.makedirs(sc)
            shutil.copy(self.scene, os.path.join(sc, "scene_000.pcd"))
            shutil.copy(self.truth, os.path.join(sc, "scene_000.json"))
            shutil.copy(f, os.path.join(sc, "scene_001.pcd"))
            with open(self.truth) as t:
                truth = json.load(t)
            truth["file"] = "scene_001.pcd"
            with open(os.path.join(sc, "scene_001.json"), "w") as t:
                json.dump(truth, t)
            before = sorted(os.listdir(sc))
            problems.append(refused(work, ["evaluate", "--models", MODELS, "--json", js, sc], "scene_001.pcd", expect,
                                    [js]))
            if sorted(os.listdir(sc)) != before:
                problems.append("evaluate on %s: wrote into the scenes folder" % name)
        return problems

    def model_case(self, c, work):
        f = os.path.join(DATA, "bad", c["file"])
        name, expect = os.path.basename(c["file"]), c["expect"]
        js = os.path.join(work, "out.json")
        refused = self.check_refused
        problems = [refused(work, ["model", "show", f], name, expect)]
        # A library holding only this file: detect and evaluate name the file and its problem.
        lib = os.path.join(work, "lib")
        os.makedirs(lib)
        shutil.copy(f, lib)
        problems.append(refused(work, ["detect", "--models", lib, "--json", js, self.scene], name, expect, [js]))
        problems.append(refused(work, ["evaluate", "--models", lib, "--json", js, os.path.dirname(self.scene)], name,
                                expect, [js]))
        shutil.rmtree(lib)
        # Among good models it is reported on one line and skipped; detection goes on.
        os.makedirs(lib)
        shutil.copy(f, lib)
        shutil.copy(os.path.join(MODELS, "chair.fgm.json"), lib)
        shutil.copy(os.path.join(MODELS, "chair.pcd"), lib)
        rc, text, err = run("detect", "--models", lib, "--json", js, self.scene)
        warnings = [l for l in err.splitlines() if name in l]
        if rc != 0 or len(warnings) != 1 or expect not in warnings[0]:
            problems.append("detect with %s among good models: exit %d, stderr %r" % (name, rc, err))
        else:
            with open(js) as j:
                strict_json(j.read())
        return problems

    def test_every_bad_cloud_through_every_command(self):
        self.assertGreaterEqual(self.each_case("cloud", self.cloud_case), 40)

    def test_every_bad_model_through_every_command(self):
        self.assertGreaterEqual(self.each_case("model", self.model_case), 30)

    def test_a_file_without_read_permission(self):
        if not shutil.which("setpriv") and os.geteuid() == 0:
            self.skipTest("root reads every file and setpriv is missing")
        os.chmod(self.tmp, 0o755)
        f = os.path.join(self.tmp, "locked.pcd")
        shutil.copy(self.views[0], f)
        os.chmod(f, 0)
        user = 65534 if os.geteuid() == 0 else None  # root reads every file: run as nobody
        for args in (["info", f], ["extract", f], ["detect", "--models", MODELS, f],
                     ["author", "--name", "x", "--class", "chair", "--out", "/nonexistent/x.fgm.json", f]):
            rc, _, err = run(*args, user=user)
            lines = err.strip().splitlines()
            self.assertEqual(rc, 2, (args, err))
            self.assertEqual(len(lines), 1, err)
            self.assertIn("locked.pcd", lines[0])
            self.assertIn("ermission denied", lines[0])
        m = os.path.join(self.tmp, "locked.fgm.json")
        shutil.copy(os.path.join(MODELS, "chair.fgm.json"), m)
        os.chmod(m, 0)
        rc, _, err = run("model", "show", m, user=user)
        self.assertEqual(rc, 2, err)
        self.assertIn("ermission denied", err)

    def test_a_folder_is_no_model_file(self):
        rc, _, err = run("model", "show", os.path.join(DATA, "bad", "clouds"))
        self.assertEqual(rc, 2)
        self.assertIn("directory", err)

    def test_a_failed_write_keeps_the_previous_file(self):
        """A read-only folder and a full disk (RLIMIT_FSIZE: writes past 64 KiB fail with EFBIG)."""
        out = os.path.join(self.tmp, "keep.pcd")
        with open(out, "w") as f:
            f.write("precious")
        model = os.path.join(self.tmp, "keep_model.fgm.json")
        shutil.copy(os.path.join(MODELS, "chair.fgm.json"), model)
        model_cloud = os.path.join(self.tmp, "keep_model.pcd")  # author writes NAME.pcd beside the model
        shutil.copy(os.path.join(MODELS, "chair.pcd"), model_cloud)

        def slurp(p):
            with open(p, "rb") as f:
                return f.read()

        before_model, before_cloud = slurp(model), slurp(model_cloud)

        def full_disk():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (65536, 65536))

        for args in (["level", self.views[0], "--out", out, "--force"],
                     ["register", "--out", out, "--force", *self.views],
                     ["author", "--name", "keep_model", "--class", "chair", "--out", model, "--force",
                      "--report", os.path.join(self.tmp, "report.json"), *self.views]):
            rc, _, err = run(*args, preexec=full_disk)
            self.assertEqual(rc, 3, (args, err))  # an output error, not bad input
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn("disk full", err)
            self.assertEqual(slurp(out), b"precious")
            self.assertEqual(slurp(model), before_model)
            self.assertEqual(slurp(model_cloud), before_cloud)
            self.assertEqual(sorted(os.listdir(self.tmp)), ["keep.pcd", "keep_model.fgm.json", "keep_model.pcd"], args)
        if os.geteuid() != 0 or shutil.which("setpriv"):
            ro = os.path.join(self.tmp, "ro")
            os.makedirs(ro)
            shutil.copy(out, os.path.join(ro, "keep.pcd"))
            os.chmod(ro, 0o555)
            os.chmod(self.tmp, 0o755)
            user = 65534 if os.geteuid() == 0 else None
            rc, _, err = run("level", self.views[0], "--out", os.path.join(ro, "keep.pcd"), "--force", user=user)
            self.assertEqual(rc, 3, err)
            self.assertIn("ermission denied", err)
            self.assertEqual(slurp(os.path.join(ro, "keep.pcd")), b"precious")
            self.assertEqual(os.listdir(ro), ["keep.pcd"])

    def test_no_case_needs_more_than_2_gb(self):
        """Every corpus file refused by `info` (clouds) or `model show` (models) under `ulimit -v 2000000`: a
        size field that announces gigabytes is refused before anything is allocated for it."""
        if SANITIZED:
            self.skipTest("an address-space limit and AddressSanitizer do not mix")

        def limited():
            resource.setrlimit(resource.RLIMIT_AS, (2_000_000 * 1024, 2_000_000 * 1024))

        problems = []
        for c in self.cases:
            f = os.path.join(DATA, "bad", c["file"])
            args = ["model", "show", f] if c["kind"] == "model" else ["extract" if "info" in c.get("accepted_by", [])
                                                                      else "info", f]
            rc, _, err = run(*args, preexec=limited)
            if rc != 2 or c["expect"] not in err:
                problems.append("%s: exit %d, %r" % (c["file"], rc, err))
        self.assertEqual(problems, [])

    def test_twenty_million_points_are_refused_before_anything_is_allocated(self):
        """The default limit is 20 million points; a header that promises more is refused at once, at a
        small fraction of what the points would need (docs/RELIABILITY.md "Resource bounds")."""
        if SANITIZED:
            self.skipTest("an address-space limit and AddressSanitizer do not mix")
        f = os.path.join(self.tmp, "twenty_million.pcd")
        n = 20_000_001
        with open(f, "wb") as fh:
            fh.write(("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n"
                      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\nDATA binary\n" % (n, n)).encode())
            fh.truncate(fh.tell() + 12 * n)  # a sparse file: 240 MB that take no disk
        def limited():
            resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))  # 1 GiB: the points alone need 320 MB
        rc, _, err = run("info", f, preexec=limited)
        self.assertEqual(rc, 2, err)
        self.assertIn("limit", err)
        self.assertIn("--max-points", err)
        rc, _, err = run("extract", f, "--max-points", "1000", preexec=limited)
        self.assertEqual(rc, 2, err)

    def test_memory_stays_within_the_documented_budget(self):
        """docs/RELIABILITY.md "Resource bounds": a cloud's peak memory is its file's size, 20 bytes a point
        (position, colour, label) and about 60 MB besides; checked on 4.2 million points, where 20 million
        points with colour and label need about 0.9 GB."""
        if SANITIZED:
            self.skipTest("AddressSanitizer's shadow memory inflates the resident size")
        out = os.path.join(self.tmp, "big")
        rc, _, err = run("simulate", "views", "--furniture", "dining_table", "--count", "1", "--width", "2048",
                         "--height", "2048", "--encoding", "binary", "--out", out)
        self.assertEqual(rc, 0, err)
        f = os.path.join(out, "view_00.pcd")
        points, size = 2048 * 2048, os.path.getsize(f)
        budget = size + 20 * points + 100 * 2**20  # 60 MB measured besides; 40 MB of slack
        for args in (["info", f], ["extract", f, "--json", os.path.join(self.tmp, "big.json")],
                     ["detect", "--models", MODELS, f]):
            with open(os.path.join(self.tmp, "stderr"), "w") as e:
                p = subprocess.Popen([CLI, *args], stdout=subprocess.DEVNULL, stderr=e)
                _, status, usage = os.wait4(p.pid, 0)
            peak = usage.ru_maxrss * 1024
            self.assertEqual(os.waitstatus_to_exitcode(status), 0, open(os.path.join(self.tmp, "stderr")).read())
            self.assertLess(peak, budget, "%s: peak %.0f MB over the budget of %.0f MB" % (args[0], peak / 2**20,
                                                                                       budget / 2**20))


if __name__ == "__main__":
    CLI, DATA, MODELS = sys.argv[1], sys.argv[2], sys.argv[3]
    unittest.main(argv=sys.argv[:1], verbosity=2)
