"""Read a Synergy Workbench model folder and decode latent codes to grasps, with numpy alone.

A model folder holds `manifest.json` and `weights.safetensors` (docs/formats.md). This module
loads both and computes what `synergy decode` computes:

    CVAE:  h = tanh(z Wz + bz + c Wc)            c: one-hot of the object over manifest "conditions"
           h = tanh(h W + b)                     for each further hidden layer (dec.h1, dec.h2, ...)
           u = sigmoid(h Wout + bout)            the training scale, 0..1 per joint
    PCA:   u = z components^T + mean
    grasp (degrees) = scale_min_deg + u * scale_span_deg

Weights are stored input-major (a layer's `w` is in x out), so a layer is `x @ w + b`. The
safetensors package is used when it is installed; otherwise the file is read directly (an
8-byte little-endian header length, a JSON header, then the raw little-endian tensors).

    python3 examples/python/decode.py MODEL_DIR CODES.csv     # CSV like `synergy decode`
"""

import json
import struct
from pathlib import Path

import numpy as np

_DTYPES = {"F32": "<f4", "F64": "<f8"}


def read_safetensors(path):
    """Every tensor of a .safetensors file, by name, as numpy arrays."""
    try:
        from safetensors.numpy import load_file
    except ImportError:
        load_file = None
    if load_file is not None:
        return load_file(str(path))
    data = Path(path).read_bytes()
    (length,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + length])
    body = data[8 + length :]
    tensors = {}
    for name, entry in header.items():
        if name == "__metadata__":
            continue
        start, end = entry["data_offsets"]
        dtype = _DTYPES[entry["dtype"]]
        tensors[name] = np.frombuffer(body[start:end], dtype=dtype).reshape(entry["shape"])
    return tensors


def _sigmoid(a):
    return 1.0 / (1.0 + np.exp(-a))


class Model:
    """A trained model: its manifest and weights, able to decode codes to degrees."""

    def __init__(self, folder):
        folder = Path(folder)
        self.manifest = json.loads((folder / "manifest.json").read_text())
        self.weights = {
            k: np.asarray(v, dtype=np.float64)
            for k, v in read_safetensors(folder / "weights.safetensors").items()
        }
        self.kind = self.manifest["kind"]
        self.joints = self.manifest["joints"]
        self.dz = self.manifest["sizes"]["dz"]
        self.lo = np.asarray(self.manifest["scale_min_deg"], dtype=np.float64)
        self.span = np.asarray(self.manifest["scale_span_deg"], dtype=np.float64)

    def one_hot(self, objects):
        conditions = self.manifest["conditions"]
        c = np.zeros((len(objects), len(conditions)))
        for i, o in enumerate(objects):
            if o not in conditions:
                raise ValueError(f"object {o} is not one the model was trained on ({conditions})")
            c[i, conditions.index(o)] = 1.0
        return c

    def decode_unit(self, z, objects):
        """Codes (n x d_z) of objects (n object ids) in the training scale, n x D."""
        z = np.asarray(z, dtype=np.float64)
        if z.ndim != 2 or z.shape[1] != self.dz:
            raise ValueError(f"codes must be n x {self.dz}, got shape {z.shape}")
        w = self.weights
        if self.kind == "pca":
            return z @ w["pca.components"].T + w["pca.mean"]
        h = np.tanh(z @ w["dec.in.z.w"] + w["dec.in.z.b"] + self.one_hot(objects) @ w["dec.in.c.w"])
        layer = 1
        while f"dec.h{layer}.w" in w:
            h = np.tanh(h @ w[f"dec.h{layer}.w"] + w[f"dec.h{layer}.b"])
            layer += 1
        return _sigmoid(h @ w["dec.out.w"] + w["dec.out.b"])

    def decode(self, z, objects):
        """Codes (n x d_z) of objects to grasps in degrees, n x D (columns: self.joints)."""
        return self.lo + self.decode_unit(z, objects) * self.span


def read_codes(path):
    """A codes CSV (`object`, optional `grasp`, `z1..zK`, optional `s1..sK`): objects, grasps
    (or None) and the n x K code matrix."""
    import csv

    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], [r for r in rows[1:] if r]
    zs = sorted((c for c in header if c[:1] == "z" and c[1:].isdigit()), key=lambda c: int(c[1:]))
    objects = [int(r[header.index("object")]) for r in body]
    grasps = [int(r[header.index("grasp")]) for r in body] if "grasp" in header else None
    z = np.array([[float(r[header.index(c)]) for c in zs] for r in body], dtype=np.float64)
    return objects, grasps, z.reshape(len(body), len(zs))
