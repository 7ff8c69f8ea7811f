#!/usr/bin/env python3
"""Writes the bad-input corpus (tests/data/bad/): clouds, depth images and model files that FurniGraph must
refuse with exit code 2 and one line naming the file and the problem. Reproducible: the same bytes every
run (no randomness but a fixed-seed LCG). docs/RELIABILITY.md lists every case and what the tool says.

    tests/data/bad/make_corpus.py            # rewrites clouds/, models/ and MANIFEST.json
    tests/data/bad/make_corpus.py --table build/bin/furnigraph-cli   # the table of docs/RELIABILITY.md

MANIFEST.json: [{"file": "clouds/x.pcd", "kind": "cloud"|"model", "expect": "substring of the message",
                 "case": "what is wrong"}]. Cases that git cannot hold (a file without read permission) are
made by the tests themselves (tests/cli/test_bad_corpus.py)."""
import json, math, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
NAN = float("nan")
INF = float("inf")
manifest = []


def put(rel, data, kind, expect, case, accepted_by=()):
    """accepted_by: the readers that rightly take this file (a cloud without a floor is a fine cloud to
    describe or to look at; it is no scene to level, extract, register or detect in)."""
    path = os.path.join(HERE, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    manifest.append({"file": rel, "kind": kind, "expect": expect, "case": case})
    if accepted_by:
        manifest[-1]["accepted_by"] = list(accepted_by)


def header(data_kind, n, width=None, height=1, fields="x y z", viewpoint="0 0 0 1 0 0 0", points=None):
    k = len(fields.split())
    return ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS %s\nSIZE %s\nTYPE %s\nCOUNT %s\n"
            "WIDTH %s\nHEIGHT %s\nVIEWPOINT %s\nPOINTS %s\nDATA %s\n" %
            (fields, " ".join(["4"] * k), " ".join(["F"] * k), " ".join(["1"] * k), n if width is None else width,
             height, viewpoint, n if points is None else points, data_kind)).encode()


def binary(pts):
    return b"".join(struct.pack("<3f", *p) for p in pts)


def pcd_binary(pts, **kw):
    return header("binary", len(pts), **kw) + binary(pts)


def pcd_ascii(pts, **kw):
    return header("ascii", len(pts), **kw) + "".join("%.6g %.6g %.6g\n" % p for p in pts).encode()


def lzf(data):
    """LZF (liblzf's format) that only looks back 4 and 12 bytes: enough for repetitive data, exact for any."""
    out, lit, i, n = bytearray(), bytearray(), 0, len(data)

    def flush():
        while lit:
            chunk = lit[:32]
            out.append(len(chunk) - 1)
            out.extend(chunk)
            del lit[:32]

    while i < n:
        best, dist = 0, 0
        for d in (4, 12):
            if i < d:
                continue
            m = min(264, n - i)
            if data[i:i + m] == data[i - d:i - d + m]:
                length = m
            else:
                length = 0
                while length < m and data[i + length] == data[i - d + length]:
                    length += 1
            if length > best:
                best, dist = length, d
        if best >= 3:
            flush()
            off = dist - 1
            code = best - 2
            if code < 7:
                out.append((code << 5) | (off >> 8))
            else:
                out.append((7 << 5) | (off >> 8))
                out.append(code - 7)
            out.append(off & 0xFF)
            i += best
        else:
            lit.append(data[i])
            i += 1
    flush()
    return bytes(out)


def pcd_compressed(pts, **kw):
    soa = b"".join(struct.pack("<%df" % len(pts), *[p[c] for p in pts]) for c in range(3))
    packed = lzf(soa)
    return header("binary_compressed", len(pts), **kw) + struct.pack("<II", len(packed), len(soa)) + packed


class Lcg:
    def __init__(self, seed):
        self.s = seed

    def uniform(self, a=0.0, b=1.0):
        self.s = (self.s * 6364136223846793005 + 1442695040888963407) % (1 << 64)
        return a + (b - a) * ((self.s >> 11) / float(1 << 53))


def grid(nx, ny, fn):
    return [fn(i / (nx - 1), j / (ny - 1)) for j in range(ny) for i in range(nx)]


def room_with_box(scale=1.0):
    """A 4 x 3 m floor and a 0.8 m box on it, in metres times `scale`."""
    pts = grid(80, 60, lambda u, v: (4 * u - 2, 3 * v - 1.5, 0.0))
    for k in range(4):  # the box's sides
        pts += grid(20, 16, lambda u, v, k=k: [(-0.4 + 0.8 * u, -0.4, 0.8 * v), (0.4, -0.4 + 0.8 * u, 0.8 * v),
                                               (0.4 - 0.8 * u, 0.4, 0.8 * v), (-0.4, 0.4 - 0.8 * u, 0.8 * v)][k])
    pts += grid(20, 20, lambda u, v: (-0.4 + 0.8 * u, -0.4 + 0.8 * v, 0.8))
    return [(x * scale, y * scale, z * scale) for x, y, z in pts]


def png(width, height, bit_depth, colour_type, rows):
    """A PNG without a library: rows are bytes per row (filter byte added here)."""
    raw = b"".join(b"\0" + r for r in rows)

    def chunk(tag, body):
        return struct.pack(">I", len(body)) + tag + body + struct.pack(">I", zlib.crc32(tag + body) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def clouds():
    ten = [(i * 0.1, 0.0, 1.0) for i in range(10)]
    C = "cloud"
    # --- structure: the reader refuses these before it allocates for the points
    put("clouds/empty.pcd", b"", C, "empty file", "an empty file")
    put("clouds/wrong_magic.pcd", b"\x89PNG\r\n\x1a\n" + bytes(range(256)), C, "not a PCD file",
        "another format's bytes (a PNG) under a .pcd name")
    put("clouds/text.pcd", b"hello, this is not a point cloud\n", C, "not a PCD file", "a text file")
    put("clouds/truncated_ascii.pcd", header("ascii", 10) + b"0 0 1\n0.1 0 1\n0.2 0", C, "truncated",
        "ascii data stops after 2 of 10 points")
    put("clouds/truncated_binary.pcd", header("binary", 10) + binary(ten)[:57], C, "truncated",
        "binary data stops inside point 5 of 10")
    comp = pcd_compressed(ten)
    put("clouds/truncated_compressed.pcd", comp[:len(comp) - 7], C, "truncated",
        "binary_compressed data shorter than its size header says")
    put("clouds/compressed_no_size.pcd", header("binary_compressed", 10) + b"\1\0", C, "no size header",
        "binary_compressed data without its 8-byte size header")
    bad = bytearray(comp)
    hdr_len = len(header("binary_compressed", 10))
    for k in range(hdr_len + 8, len(bad)):
        bad[k] = 0xE0  # back references before the start of the output
    put("clouds/corrupt_compressed.pcd", bytes(bad), C, "corrupt", "binary_compressed data that does not unpack")
    put("clouds/compressed_wrong_size.pcd", header("binary_compressed", 10) + struct.pack("<II", 4, 999) + b"abcd",
        C, "unpacks to", "binary_compressed size header disagrees with POINTS")
    put("clouds/mismatch_points.pcd", header("binary", 10, width=10, height=2) + binary(ten) * 2, C,
        "WIDTH*HEIGHT", "POINTS 10 but WIDTH*HEIGHT = 20")
    put("clouds/points_absurd.pcd", header("binary", 0, width=4000000000, height=4000000000,
                                          points=16000000000000000000) + binary(ten), C, "points",
        "POINTS and WIDTH*HEIGHT of 1.6e19")
    put("clouds/points_over_limit.pcd", header("binary", 0, width=30000000, height=1, points=30000000) + binary(ten),
        C, "limit", "30 million points: over the 20-million-point limit")
    put("clouds/points_not_a_number.pcd", header("binary", 0, width="ten", points="ten") + binary(ten), C,
        "not a whole number", "WIDTH ten")
    put("clouds/width_zero.pcd", header("binary", 0, width=0, points=0), C, "WIDTH or HEIGHT is 0",
        "WIDTH 0: no points")
    put("clouds/unknown_data.pcd", header("binary_zstd", 10) + binary(ten), C, "unknown PCD DATA kind",
        "DATA binary_zstd")
    put("clouds/no_data_line.pcd", header("binary", 10).replace(b"DATA binary\n", b""), C, "no DATA line",
        "a header without its DATA line")
    put("clouds/no_xyz.pcd", header("ascii", 3, fields="a b c") + b"1 2 3\n4 5 6\n7 8 9\n", C, "no x, y, z",
        "fields a b c, no coordinates")
    put("clouds/field_count_mismatch.pcd", header("ascii", 3).replace(b"SIZE 4 4 4", b"SIZE 4 4"), C,
        "same number of entries", "three FIELDS but two SIZE entries")
    put("clouds/bad_size.pcd", header("ascii", 3).replace(b"SIZE 4 4 4", b"SIZE 4 3 4"), C, "SIZE",
        "a field of SIZE 3")
    put("clouds/viewpoint_nan.pcd", pcd_ascii(ten, viewpoint="0 0 nan 1 0 0 0"), C, "VIEWPOINT",
        "a VIEWPOINT with NaN")
    put("clouds/viewpoint_zero_quaternion.pcd", pcd_ascii(ten, viewpoint="0 0 0 0 0 0 0"), C, "zero quaternion",
        "a VIEWPOINT quaternion of 0 0 0 0")
    put("clouds/viewpoint_huge.pcd", pcd_ascii(ten, viewpoint="0 0 0 1 6e55 0 0"), C, "sensible size",
        "a VIEWPOINT quaternion of 6e55 (infinite as a float; found by fuzz_pcd)")
    put("clouds/long_header.pcd", b"# " + b"x" * 70000 + b"\n" + pcd_ascii(ten), C, "header",
        "a header line of 70,000 bytes")
    put("clouds/ascii_garbage.pcd", header("ascii", 3) + b"1 2 3\n4 five 6\n7 8 9\n", C, "point",
        "a word where a number should be")
    # --- values
    put("clouds/all_nan.pcd", pcd_binary([(NAN, NAN, NAN)] * 20), C, "no finite points", "every point NaN")
    put("clouds/inf.pcd", pcd_binary([(0.0, 0.0, 1.0), (INF, 0.0, 1.0), (0.0, 1.0, 1.0)]), C, "infinite",
        "an infinite coordinate")
    put("clouds/one_point.pcd", pcd_ascii([(0.5, 0.2, 1.0)]), C, "finite point", "a single point")
    put("clouds/two_points.pcd", pcd_ascii([(0.5, 0.2, 1.0), (0.6, 0.2, 1.0), (NAN, NAN, NAN)]), C,
        "finite points", "two finite points and a NaN")
    # --- geometry: well-formed files that no step of the method can use
    put("clouds/identical_million.pcd", pcd_compressed([(0.25, -0.5, 1.5)] * 1_000_000), C, "same spot",
        "a million identical points (binary_compressed)")
    put("clouds/one_line.pcd", pcd_binary([(-1 + 0.002 * i, 0.5 * (-1 + 0.002 * i), 1.0) for i in range(1000)]), C,
        "one line", "every point on one straight line")
    put("clouds/one_plane.pcd", pcd_binary(grid(100, 100, lambda u, v: (4 * u - 2, 4 * v - 2, 0.0))), C, "one plane",
        "a bare floor: every point on one plane")
    rng = Lcg(7)
    ball = []
    for _ in range(20000):  # a sphere shell of radius 1.5 m around (0, 0, 2): no plane holds 2 % of it
        z, t = rng.uniform(-1, 1), rng.uniform(0, 2 * math.pi)
        r = math.sqrt(1 - z * z)
        ball.append((1.5 * r * math.cos(t), 1.5 * r * math.sin(t), 2.0 + 1.5 * z))
    put("clouds/no_floor.pcd", pcd_binary(ball), C, "no floor", "a ball of points: no floor-like plane at all",
        accepted_by=("info", "workbench-open"))
    put("clouds/millimetres.pcd", pcd_binary(room_with_box(1000.0)), C, "millimetres",
        "a floor and a box in millimetres (the box top 800 units up)")
    put("clouds/far_outlier.pcd", pcd_binary(room_with_box(1.0) + [(0.0, 0.0, 5.0e6)]), C, "far",
        "a room in metres with one point 5,000 km away")
    # --- PLY
    ply_head = ("ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\n"
                "property float z\nend_header\n")
    put("clouds/truncated.ply", ply_head.encode() + binary(ten), C, "truncated",
        "binary PLY: 10 of 100 vertices present")
    put("clouds/no_end_header.ply", ply_head.replace("end_header\n", "").encode(), C, "end_header",
        "a PLY header without end_header")
    put("clouds/wrong_magic.ply", b"plx\n" + ply_head.encode()[4:], C, "not a PLY file", "a misspelt magic word")
    put("clouds/bad_property.ply", ply_head.replace("property float y", "property quaternion y").encode() + binary(ten),
        C, "quaternion", "a property of an unknown type")
    put("clouds/ascii_short.ply", ply_head.replace("binary_little_endian", "ascii").encode() + b"0 0 1\n1 0 1\n", C,
        "vertices", "ascii PLY: 2 of 100 vertex lines")
    put("clouds/vertex_absurd.ply", ply_head.replace("vertex 100", "vertex 99999999999999").encode() + binary(ten), C,
        "limit", "element vertex 1e14")
    # --- depth images
    put("clouds/not_a_png.png", b"this is no png\n", C, "cannot decode", "text under a .png name")
    put("clouds/depth_8bit.png", png(4, 4, 8, 0, [bytes([10, 20, 30, 40])] * 4), C, "16-bit",
        "an 8-bit grey image where a 16-bit depth image belongs")
    put("clouds/depth_zero.png", png(4, 4, 16, 0, [b"\0" * 8] * 4), C, "no finite points",
        "a 16-bit depth image with no reading (all 0)")
    noisy = Lcg(11)
    rows = [b"".join(struct.pack(">H", 4000 + int(noisy.uniform(0, 2000))) for _ in range(64)) for _ in range(64)]
    whole = png(64, 64, 16, 0, rows)
    put("clouds/truncated_depth.png", whole[:len(whole) // 2], C, "cannot decode", "a 16-bit PNG cut in half")
    # --- sizes announced by a few bytes: refused before anything is allocated for them
    # 131,000 points of 32,780 bytes (a field of COUNT 4096 doubles): 4.29 GB in 145 bytes of LZF.
    bomb = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z pad\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 4096\n"
            "WIDTH 131000\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 131000\nDATA binary_compressed\n").encode()
    put("clouds/compressed_bomb.pcd", bomb + struct.pack("<II", 4, 131000 * 32780) + b"\x00\x00\xe0\xff", C,
        "cannot unpack", "binary_compressed: 4 bytes announcing 4.29 GB unpacked")
    put("clouds/count_bomb.pcd", header("binary", 20000000, fields="x y z").replace(
        b"COUNT 1 1 1", b"COUNT 1 1 4096") + b"\0" * 64, C, "more data",
        "20 million points of 16 KB each (COUNT 4096) announced by a 200-byte header")
    put("clouds/depth_huge_ihdr.png", png(1000000, 1000000, 16, 0, [b"\0" * 8] * 4), C, "more than the limit",
        "a depth PNG whose header says 1e6 x 1e6 pixels")
    put("clouds/depth_bomb.png", png(4500, 4500, 16, 0, [b"\0" * 9000] * 4500), C, "more than the limit",
        "a 60 KB depth PNG that unpacks to 40 MB of zeros: 20.25 million pixels, over the point limit")
    corrupt = png(64, 64, 16, 0, rows)
    idat = corrupt.index(b"IDAT")
    body = bytes(b ^ 0x5A for b in corrupt[idat + 4 + 2:idat + 4 + 40])
    tampered = corrupt[:idat + 4 + 2] + body + corrupt[idat + 4 + 40:]
    length = struct.unpack(">I", corrupt[idat - 4:idat])[0]
    crc = zlib.crc32(tampered[idat:idat + 4 + length]) & 0xFFFFFFFF
    tampered = tampered[:idat + 4 + length] + struct.pack(">I", crc) + tampered[idat + 8 + length:]
    put("clouds/depth_corrupt_data.png", tampered, C, "corrupt PNG",
        "a depth PNG whose chunks are sound but whose pixel data does not inflate (libpng's own complaint)")
    put("clouds/escape_keyword.pcd", b"VERSION 0.7\nFIELDS x y z\n\x1b[2J\x1b[31mRED 1\n", C, "\\x1B[2J",
        "an escape sequence as a header keyword: shown as \\x1B, never sent to the terminal")
    # --- names
    put("clouds/cloud.xyz", b"0 0 0\n1 1 1\n", C, "unknown file kind", "an extension FurniGraph does not read")
    put("clouds/a_directory.pcd/README", b"A folder named like a cloud.\n", C, "is a directory",
        "a folder where a file belongs (the entry is the folder a_directory.pcd)")
    manifest[-1]["file"] = "clouds/a_directory.pcd"


def models():
    with open(os.path.join(ROOT, "models", "chair.fgm.json")) as f:
        base = json.load(f)
    M = "model"

    def edited(name, edit, expect, case):
        d = json.loads(json.dumps(base))
        d["cloud"] = ""  # the corpus holds no clouds for its models
        d["parameters"] = {}  # smaller files; both are optional
        for s in d["provenance"]["sources"]:
            s.pop("registration", None)
        edit(d)
        put("models/" + name, json.dumps(d), M, expect, case)

    def drop(*path):
        def f(d):
            for k in path[:-1]:
                d = d[k]
            del d[path[-1]]
        return f

    def setp(value, *path):
        def f(d):
            for k in path[:-1]:
                d = d[k]
            d[path[-1]] = value
        return f

    put("models/empty.fgm.json", b"", M, "empty file", "an empty file")
    put("models/not_json.fgm.json", b"{ this is not json", M, "not JSON", "text that is not JSON")
    put("models/truncated.fgm.json", json.dumps(base)[:400], M, "not JSON", "a model file cut short")
    put("models/array.fgm.json", b"[1, 2, 3]", M, "expected an object", "a JSON array, not an object")
    put("models/binary.fgm.json", bytes(range(256)) * 4, M, "not JSON", "binary bytes")
    put("models/overflow.fgm.json", json.dumps(base).replace('"version": 1', '"version": 1e999', 1), M,
        "number overflow", "a number too large for a double (1e999)")
    edited("newer.fgm.json", setp(2, "version"), "newer", "format version 2 (newer than this FurniGraph)")
    edited("version_zero.fgm.json", setp(0, "version"), "version: must be at least 1", "format version 0")
    edited("wrong_format.fgm.json", setp("furnigraph-scene", "format"), "format", "another format's name")
    edited("no_nodes.fgm.json", drop("nodes"), "nodes: missing", "the nodes array missing")
    edited("empty_nodes.fgm.json", setp([], "nodes"), "nodes: must not be empty", "no nodes")
    edited("name_number.fgm.json", setp(5, "name"), "name: expected a string", "name is a number")
    edited("area_string.fgm.json", setp("big", "nodes", 0, "features", "area"), "nodes[0].features.area: expected a number",
           "an area that is a string")
    edited("missing_height.fgm.json", drop("nodes", 1, "features", "height"), "nodes[1].features.height: missing",
           "a node without its height")
    edited("center_null.fgm.json", setp(None, "nodes", 0, "center", 0), "nodes[0].center[0]: expected a number",
           "null in a centre (how NaN ends up in JSON)")
    edited("center_short.fgm.json", setp([0, 1], "nodes", 0, "center"), "nodes[0].center: expected an array of 3",
           "a centre of two numbers")
    edited("type_unknown.fgm.json", setp("table", "nodes", 0, "type"), "nodes[0].type", "an unknown component type")
    edited("id_string.fgm.json", setp("one", "nodes", 0, "id"), "nodes[0].id: expected a whole number", "id \"one\"")
    edited("id_huge.fgm.json", setp(2 ** 40, "nodes", 0, "id"), "nodes[0].id", "an id beyond 32 bits")
    edited("duplicate_id.fgm.json", lambda d: d["nodes"][1].update(id=d["nodes"][0]["id"]), "duplicate id",
           "two nodes with the same id")
    edited("dangling_edge.fgm.json", lambda d: d["edges"].append([d["nodes"][0]["id"], 999]), "no node with id 999",
           "an edge to a node that does not exist")
    edited("dangling_opposite.fgm.json", lambda d: d["opposite"].append([998, d["nodes"][0]["id"]]),
           "no node with id 998", "an opposite pair naming a missing node")
    edited("self_edge.fgm.json", lambda d: d["edges"].append([d["nodes"][0]["id"]] * 2), "to itself",
           "an edge from a node to itself")
    edited("edge_triple.fgm.json", lambda d: d["edges"].append([0, 1, 2]), "expected a pair", "an edge of three ids")
    edited("two_mains.fgm.json", lambda d: [n.update(main=True) for n in d["nodes"]], "exactly one node",
           "every node marked main")
    edited("negative_weight.fgm.json", lambda d: d["subgraphs"][0]["weights"].__setitem__(0, -1), "must not be negative",
           "a negative subgraph weight")
    edited("huge_weight.fgm.json", lambda d: d["subgraphs"][0]["weights"].__setitem__(0, 1e300), "weights[0]",
           "a weight of 1e300 (infinite as a float)")
    edited("negative_node_weight.fgm.json", setp(-0.5, "nodes", 0, "weight"), "nodes[0].weight: must not be negative",
           "a negative node weight")
    edited("weights_count.fgm.json", lambda d: d["subgraphs"][0]["weights"].append(0.1), "one weight per node",
           "more subgraph weights than nodes")
    edited("negative_uncertainty.fgm.json", setp(-0.01, "nodes", 0, "uncertainty", "area"),
           "nodes[0].uncertainty.area: must not be negative", "a negative uncertainty")
    edited("negative_feature_weight.fgm.json", setp(-1, "feature_weights", "leg", "height"),
           "feature_weights.leg.height: must not be negative", "a negative feature weight")
    edited("huge_points.fgm.json", setp(1e30, "nodes", 0, "points"), "nodes[0].points", "a point count of 1e30")
    edited("front_zero.fgm.json", setp([0, 0], "front"), "front: must not be zero", "a zero front direction")
    edited("no_subgraphs.fgm.json", setp([], "subgraphs"), "subgraphs: must not be empty", "no subgraphs")
    edited("bad_quadrant.fgm.json", setp(["north"], "subgraphs", 0, "quadrants"), "quadrants[0]",
           "a quadrant called north")
    edited("transform_rows.fgm.json", lambda d: d["provenance"]["sources"][0]["transform"].pop(),
           "transform: expected 4 rows", "a source transform of three rows")
    def nested(depth):
        return "[" * depth + "]" * depth

    text = json.dumps(dict(base, cloud="", parameters={}))
    put("models/deep_parameters.fgm.json", text.replace('"parameters": {}', '"parameters": ' + nested(100000), 1), M,
        "nested more than 64 deep", "parameters nested 100,000 deep (crashed the JSON writer's recursion)")
    put("models/deep_registration.fgm.json", text.replace('"registration": ', '"registration": ' + nested(100000) +
                                                          ', "was": ', 1), M, "nested more than 64 deep",
        "provenance.sources[0].registration nested 100,000 deep")
    leg = [n for n in base["nodes"] if n["type"] == "leg"][0]

    def many(d):
        top = max(n["id"] for n in d["nodes"])
        d["nodes"] += [dict(leg, id=top + 1 + k, main=False) for k in range(257 - len(d["nodes"]))]
        for s in d["subgraphs"]:
            s["nodes"] = [n["id"] for n in d["nodes"]]
            s["weights"] = [0.01] * len(d["nodes"])
    edited("many_nodes.fgm.json", many, "more than the 256 a model may have",
           "257 nodes (the detector's assignment is cubic in them)")
    edited("name_path.fgm.json", setp("../victim", "name"), "name: must be a plain file name",
           "name ../victim (NAME.pcd would be written outside the model's folder)")
    edited("cloud_path.fgm.json", setp("../../victim.pcd", "cloud"), "cloud: must be a plain file name",
           "the cloud a folder up")
    edited("name_newline.fgm.json", setp("chair\nwrote chair.pcd", "name"), "control characters",
           "a newline in the name (it would split the one-line message)")
    put("models/not_utf8.fgm.json", text.replace('"name": "', '"name": "\xff', 1).encode("latin-1"), M,
        "ill-formed UTF-8", "a name with a byte that is not UTF-8")
    edited("main_vertical.fgm.json", lambda d: [n.update(type="vertical") for n in d["nodes"] if n["main"]],
           "must be a horizontal plane", "the main node a vertical plane")


def table(cli):
    """Markdown rows for docs/RELIABILITY.md: each case and what furnigraph-cli says of it."""
    import subprocess
    with open(os.path.join(HERE, "MANIFEST.json")) as f:
        cases = json.load(f)
    for c in cases:
        path = os.path.join(HERE, c["file"])
        args = ["model", "show", path] if c["kind"] == "model" else [
            "extract" if "info" in c.get("accepted_by", []) else "info", path]
        p = subprocess.run([cli, *args], capture_output=True, text=True)
        msg = p.stderr.strip().replace(HERE + "/", "").replace("|", "\\|")
        print("| `%s` | %s | %d | %s |" % (c["file"], c["case"], p.returncode, msg))


if __name__ == "__main__":
    import sys
    if len(sys.argv) == 3 and sys.argv[1] == "--table":
        table(sys.argv[2])
        sys.exit(0)
    clouds()
    models()
    with open(os.path.join(HERE, "MANIFEST.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    print("wrote %d cases to %s" % (len(manifest), HERE))
