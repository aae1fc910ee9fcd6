#!/usr/bin/env bash
# tests/fuzz/make_corpus.sh: writes the fuzz seed corpus.
#   tests/fuzz/make_corpus.sh [path/to/hiersah]     (default: build/hiersah)
# corpus/gltf/: small generated scenes (hiersah gen with tiny n, .glb and
#   .gltf, a few KB each) and hand-made edge cases (external buffer b.bin
#   and image img.png, which the harness puts next to the input; data URIs;
#   strides; sparse and normalized accessors; quantized positions; uint8
#   indices; TRS and matrix nodes; instancing; cameras; a non-TRIANGLES
#   primitive; a .glb with a BIN chunk).
# corpus/kd/: inputs for fuzz_kd.c's decoder (a header of 6 parameter
#   bytes, then meshes, nodes and rays; see decode_scene there).
# Deterministic: the same files every run.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
exe=${1:-$here/../../build/hiersah}
g=$here/corpus/gltf
k=$here/corpus/kd
rm -rf "$g" "$k"
mkdir -p "$g" "$k"

gen() { "$exe" gen "$@" >/dev/null; }
gen soup --n 1 -o "$g/soup1.glb"
gen soup --n 12 --seed 2 -o "$g/soup12.gltf"
gen soup --n 40 --seed 3 -o "$g/soup40.glb"
gen wide --n 2 -o "$g/wide2.glb"
gen wide --n 16 -o "$g/wide16.gltf"
gen random --n 64 -o "$g/random64.glb"
gen overlap --n 256 -o "$g/overlap256.glb"
gen wide --n 64 --seed 5 -o "$g/wide64.glb"

python3 - "$g" "$k" <<'PY'
import base64, json, struct, sys
g, k = sys.argv[1], sys.argv[2]

def w(name, obj):
    with open(f"{g}/{name}", "w") as f:
        f.write(json.dumps(obj, separators=(",", ":")))

tri = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
idx16 = struct.pack("<3H", 0, 1, 2)
asset = {"version": "2.0"}
uri = "data:application/octet-stream;base64,"

def mesh_doc(buf, views, accs, prim, nodes=None, extra=None):
    d = {"asset": asset, "buffers": buf, "bufferViews": views, "accessors": accs,
         "meshes": [{"primitives": [prim]}],
         "nodes": nodes or [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0}
    if extra: d.update(extra)
    return d

pos_acc = {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
           "min": [0, 0, 0], "max": [1, 1, 0]}
# External buffer b.bin (positions then uint16 indices).
w("external.gltf", mesh_doc([{"uri": "b.bin", "byteLength": 256}],
    [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    [pos_acc, {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    {"attributes": {"POSITION": 0}, "indices": 1}))
# Data URI, non-indexed, with an (unused) image.
data = base64.b64encode(tri).decode()
w("datauri.gltf", mesh_doc([{"uri": uri + data, "byteLength": 36}],
    [{"buffer": 0, "byteLength": 36}], [pos_acc], {"attributes": {"POSITION": 0}},
    extra={"images": [{"uri": "img.png"}]}))
# Strided positions (stride 16) and uint8 indices.
strided = b"".join(tri[i * 12:i * 12 + 12] + b"\0\0\0\0" for i in range(3))
u8i = bytes([0, 1, 2, 0])
w("strided.gltf", mesh_doc([{"uri": uri + base64.b64encode(strided + u8i).decode(), "byteLength": 52}],
    [{"buffer": 0, "byteLength": 48, "byteStride": 16}, {"buffer": 0, "byteOffset": 48, "byteLength": 3}],
    [pos_acc, {"bufferView": 1, "componentType": 5121, "count": 3, "type": "SCALAR"}],
    {"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}))
# Sparse accessor over zeros: moves vertex 1 and 2.
sp = struct.pack("<2H", 1, 2) + struct.pack("<6f", 1, 0, 0, 0, 1, 0)
w("sparse.gltf", mesh_doc([{"uri": uri + base64.b64encode(sp).decode(), "byteLength": len(sp)}],
    [{"buffer": 0, "byteLength": 4}, {"buffer": 0, "byteOffset": 4, "byteLength": 24}],
    [{"componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0],
      "sparse": {"count": 2, "indices": {"bufferView": 0, "componentType": 5123},
                 "values": {"bufferView": 1}}}],
    {"attributes": {"POSITION": 0}}))
# KHR_mesh_quantization: normalized int16 positions.
q = struct.pack("<12h", 0, 0, 0, 0, 32767, 0, 0, 0, 0, 32767, 0, 0)
w("quantized.gltf", mesh_doc([{"uri": uri + base64.b64encode(q).decode(), "byteLength": 24}],
    [{"buffer": 0, "byteLength": 24, "byteStride": 8}],
    [{"bufferView": 0, "componentType": 5122, "normalized": True, "count": 3, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0]}],
    {"attributes": {"POSITION": 0}},
    extra={"extensionsUsed": ["KHR_mesh_quantization"], "extensionsRequired": ["KHR_mesh_quantization"]}))
# Instancing DAG: node 2 under both 0 and 1; TRS and matrix nodes; a
# perspective and an orthographic camera; a LINES primitive skipped.
dag_nodes = [{"children": [2], "translation": [1, 2, 3], "rotation": [0, 0, 0.7071068, 0.7071068], "scale": [2, 2, 2]},
             {"children": [2], "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 0, 0, 1]},
             {"mesh": 0},
             {"camera": 0, "translation": [0, 0, 10]},
             {"camera": 1}]
w("dag_cameras.gltf", {
    "asset": asset,
    "buffers": [{"uri": uri + base64.b64encode(tri + idx16).decode(), "byteLength": 42}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "accessors": [pos_acc, {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1},
                               {"attributes": {"POSITION": 0}, "mode": 1}]}],
    "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "aspectRatio": 1.5}},
                {"type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}}],
    "nodes": dag_nodes, "scenes": [{"nodes": [0, 1, 3, 4]}], "scene": 0})
# No scene: the parentless nodes are used.
w("noscene.gltf", {"asset": asset, "buffers": [{"uri": uri + data, "byteLength": 36}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": [pos_acc],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}], "nodes": [{"mesh": 0}]})
# A .glb with a BIN chunk and uint32 indices.
js = json.dumps({"asset": asset, "buffers": [{"byteLength": 48}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}],
    "accessors": [pos_acc, {"bufferView": 1, "componentType": 5125, "count": 3, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}]}, separators=(",", ":")).encode()
js += b" " * (-len(js) % 4)
binc = tri + struct.pack("<3I", 0, 1, 2)
glb = b"glTF" + struct.pack("<2I", 2, 12 + 8 + len(js) + 8 + len(binc)) + \
      struct.pack("<I", len(js)) + b"JSON" + js + struct.pack("<I", len(binc)) + b"BIN\x00" + binc
open(f"{g}/binchunk.glb", "wb").write(glb)

# fuzz_kd inputs: [flags a samples dig group depth] then the scene.
def kd(name, b):
    open(f"{k}/{name}", "wb").write(bytes(b))
def c(v):  # a grid coordinate: byte = 120 + 4 v for v in [-30, 29.75]
    return 120 + int(round(v * 4))
# One mesh, a unit cube's 12 triangles (8 vertices), one node.
cube_v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
cube_t = [(0,1,3),(0,3,2),(4,6,7),(4,7,5),(0,4,5),(0,5,1),(2,3,7),(2,7,6),(0,2,6),(0,6,4),(1,5,7),(1,7,3)]
def mesh(vs, ts):
    out = [len(vs) - 1, len(ts)]
    for v in vs: out += [c(a) for a in v]
    for t in ts: out += list(t)
    return out
for m, name in enumerate(["sort", "sort-clip", "scan", "hier", "hier-scan", "median"]):  # registry order
    kd(f"cube-{name}", [m << 3, 10, 14, 2, 0, 0, 0] + mesh(cube_v, cube_t) + [0, 0, 0, 0, 0] + [16] + [1] * 16)
# Coplanar, axis-aligned and degenerate triangles in the z = 0 plane.
flat_v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (2, 0, 0), (0, 0, 0)]
flat_t = [(0, 1, 2), (1, 3, 2), (0, 1, 4), (0, 0, 0), (0, 5, 1), (1, 2, 3)]
kd("coplanar", [1 | 1 << 3, 2, 2, 0, 0, 0, 0] + mesh(flat_v, flat_t) + [0, 0, 0, 0, 0] + [20] + [2, 3, 4] * 7)
# Instancing: a mesh under a chain of translated nodes, two roots, lazy-hard
# parameters (a = 2, area order, depth cap).
inst = [2 | 1 | 4 | 3 << 3, 0, 30, 5, 3, 6, 0] + mesh(cube_v, cube_t[:4])
inst += [5]  # 1 + 5 % 12 = 6 nodes
for i in range(6):
    inst += [0 if i % 2 == 0 else 1, 1, c(i), c(i / 2), c(-i)]
for i in range(5):
    inst += [2, 0, 1]
inst += [1, 30] + [1, 2, 3, 4] * 10
kd("instances", inst)
# Extreme coordinates: raw floats (0xF0 marker) and the special table.
ext = [4 << 3, 5, 5, 1, 0, 0, 0, 5, 3]
for v in (1e30, -1e30, 3e38, 1e-30, 16777216.0, 0.1):
    ext += [0xF0] + list(struct.pack(">f", v))
ext += [0xF8, 0xF9, 0xFA, 0xFB, 0xFC, 0xFD, 0xFE, 0xFF, 120, 121, 122, 123]
ext += [0, 1, 2, 3, 4, 5, 0, 2, 4] + [0, 0, 0, 0] + [12] + [0, 1, 2, 3, 4] * 8
kd("extremes", ext)
PY
ls -la "$g" "$k" | awk '{print $5, $9}'
