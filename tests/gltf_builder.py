"""A tiny glTF writer for synthetic test files, independent of skinmixer's writer.

It builds a bent strip skinned to a two-joint chain (like Khronos SimpleSkin) and lets a
test vary one feature at a time: component types, strides, sparse data, extra influence
sets, samplers, parents above the skeleton, several skins.
"""

from __future__ import annotations

import base64
import copy
import json
import struct

import numpy as np

DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


class Gltf:
    def __init__(self):
        self.json = {"asset": {"version": "2.0"}, "accessors": [], "bufferViews": [], "buffers": []}
        self.bin = bytearray()

    def view(self, data: bytes, stride: int | None = None) -> int:
        self.bin += b"\0" * ((-len(self.bin)) % 4)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if stride:
            v["byteStride"] = stride
        self.bin += data
        self.json["bufferViews"].append(v)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, arr, ctype: int = 5126, normalized: bool = False, minmax: bool = False,
                 atype: str | None = None) -> int:
        arr = np.asarray(arr)
        arr2 = arr.reshape(arr.shape[0], -1)
        data = arr2.astype(DTYPES[ctype]).tobytes()
        acc = {"bufferView": self.view(data), "componentType": ctype, "count": arr2.shape[0],
               "type": atype or TYPES[arr2.shape[1]]}
        if normalized:
            acc["normalized"] = True
        if minmax:
            acc["min"] = arr2.min(axis=0).astype(float).tolist()
            acc["max"] = arr2.max(axis=0).astype(float).tolist()
        self.json["accessors"].append(acc)
        return len(self.json["accessors"]) - 1

    def glb(self) -> bytes:
        j = copy.deepcopy(self.json)
        self.bin += b"\0" * ((-len(self.bin)) % 4)
        j["buffers"] = [{"byteLength": len(self.bin)}]
        text = json.dumps(j).encode()
        text += b" " * ((-len(text)) % 4)
        total = 28 + len(text) + len(self.bin)
        return (struct.pack("<III", 0x46546C67, 2, total) + struct.pack("<II", len(text), 0x4E4F534A) + text
                + struct.pack("<II", len(self.bin), 0x004E4942) + bytes(self.bin))

    def gltf_embedded(self) -> bytes:
        j = copy.deepcopy(self.json)
        j["buffers"] = [{"byteLength": len(self.bin),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        return json.dumps(j).encode()


def strip(n_rows: int = 5):
    """Vertices (2*n_rows, 3), triangles, and a 2-joint smooth weight ramp along y."""
    y = np.linspace(0.0, 2.0, n_rows)
    pos = np.array([[x, yy, 0.0] for yy in y for x in (-0.5, 0.5)])
    tris = []
    for r in range(n_rows - 1):
        a, b, c, d = 2 * r, 2 * r + 1, 2 * r + 2, 2 * r + 3
        tris += [[a, b, d], [a, d, c]]
    w1 = np.clip(pos[:, 1] - 0.5, 0, 1)
    weights = np.stack([1 - w1, w1, np.zeros_like(w1), np.zeros_like(w1)], axis=1)
    joints = np.tile([0, 1, 0, 0], (len(pos), 1))
    return pos, np.array(tris), joints, weights


def simple_skin(*, interpolation: str = "LINEAR", weights_ctype: int = 5126, joints_ctype: int = 5121,
                mesh_node_transform: bool = False, parent_matrix=None, nan_rows=()) -> Gltf:
    """SimpleSkin-like file: node 0 = mesh node, node 1 = root joint, node 2 = child joint;
    the float weights of vertices ``nan_rows`` all NaN (as in Quaternius' Wasp)."""
    g = Gltf()
    pos, tris, joints, weights = strip()
    weights = weights.astype(np.float64)
    weights[list(nan_rows)] = np.nan
    attrs = {"POSITION": g.accessor(pos, minmax=True)}
    attrs["JOINTS_0"] = g.accessor(joints, joints_ctype)
    if weights_ctype == 5126:
        attrs["WEIGHTS_0"] = g.accessor(weights)
    else:
        top = np.iinfo(DTYPES[weights_ctype]).max
        q = np.round(weights * top).astype(np.int64)
        q[:, 0] = top - q[:, 1:].sum(axis=1)
        attrs["WEIGHTS_0"] = g.accessor(q, weights_ctype, normalized=True)
    ind = g.accessor(tris.reshape(-1), 5123)
    ibm = np.tile(np.eye(4), (2, 1, 1))
    ibm[1, 1, 3] = -1.0    # joint 1 sits at y = 1
    ibm_acc = g.accessor(ibm.transpose(0, 2, 1).reshape(2, 16), atype="MAT4")
    times = np.array([0.0, 0.5, 1.0])
    if interpolation == "CUBICSPLINE":
        v = np.array([[0, 0, 0, 1], [0, 0, 0.38268343, 0.92387953], [0, 0, 0.70710678, 0.70710678]])
        out = np.stack([np.zeros_like(v), v, np.zeros_like(v)], axis=1).reshape(-1, 4)
    else:
        out = np.array([[0, 0, 0, 1], [0, 0, 0.38268343, 0.92387953], [0, 0, 0.70710678, 0.70710678]])
    t_acc = g.accessor(times, minmax=True)
    o_acc = g.accessor(out)
    mesh_node = {"mesh": 0, "skin": 0, "name": "strip"}
    if mesh_node_transform:   # must be ignored by readers
        mesh_node["translation"] = [5.0, 0.0, 0.0]
        mesh_node["rotation"] = [0.0, 0.0, 0.70710678, 0.70710678]
    joint_root = {"name": "root", "children": [2]}
    g.json.update({
        "scene": 0,
        "nodes": [mesh_node, joint_root, {"name": "tip", "translation": [0.0, 1.0, 0.0]}],
        "meshes": [{"primitives": [{"attributes": attrs, "indices": ind}]}],
        "skins": [{"inverseBindMatrices": ibm_acc, "joints": [1, 2]}],
        "animations": [{"name": "bend", "samplers": [{"input": t_acc, "output": o_acc, "interpolation": interpolation}],
                        "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]}],
    })
    roots = [0, 1]
    if parent_matrix is not None:
        g.json["nodes"].append({"name": "Armature", "children": [1], "matrix": list(np.asarray(parent_matrix).T.ravel())})
        roots = [0, 3]
    g.json["scenes"] = [{"nodes": roots}]
    return g
