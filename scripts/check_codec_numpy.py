"""Cross-checks bibo_motion's 263-dim codec against an independent numpy/scipy
implementation of HumanML3D's processing (process_file without uniform_skeleton, as
documented in crates/motion/src/codec.rs).

    cargo run -p bibo_motion --example export_clip -- /tmp/codec_check 0 3
    python scripts/check_codec_numpy.py /tmp/codec_check

Needs numpy and scipy (scipy provides the reference gaussian_filter1d).
"""
import sys

import numpy as np
from scipy.ndimage import gaussian_filter1d

# Unit rest directions of HumanML3D's IK (t2m_raw_offsets) and its chains.
OFFSETS = np.array([[0, 0, 0], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, -1, 0],
                    [0, 1, 0], [0, -1, 0], [0, -1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1],
                    [0, 1, 0], [1, 0, 0], [-1, 0, 0], [0, 0, 1], [0, -1, 0], [0, -1, 0],
                    [0, -1, 0], [0, -1, 0], [0, -1, 0], [0, -1, 0]], dtype=np.float64)
CHAINS = [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21],
          [9, 13, 16, 18, 20]]


def mul(a, b):
    w1, x1, y1, z1 = np.moveaxis(a, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(b, -1, 0)
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], -1)


def inv(q):
    return q * np.array([1, -1, -1, -1])


def rotate(q, v):
    qv = np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], -1)
    return mul(mul(q, qv), inv(q))[..., 1:]


def between(u, v):
    c = np.cross(u, v)
    w = np.sqrt((u * u).sum(-1, keepdims=True) * (v * v).sum(-1, keepdims=True)) + (u * v).sum(-1, keepdims=True)
    q = np.concatenate([w, c], -1)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def matrix(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def features(p, dataset_exact):
    p = p.astype(np.float64).copy()
    p[..., 1] -= p[..., 1].min() if dataset_exact else 0.0
    p -= p[0, 0] * np.array([1, 0, 1])
    across = (p[0, 2] - p[0, 1]) + (p[0, 17] - p[0, 16])
    fwd = np.cross([0, 1, 0], across / np.linalg.norm(across))
    p = rotate(np.broadcast_to(between(fwd / np.linalg.norm(fwd), np.array([0.0, 0, 1])), p.shape[:-1] + (4,)), p)
    g = p.copy()
    disp = ((g[1:, [7, 10, 8, 11]] - g[:-1, [7, 10, 8, 11]]) ** 2).sum(-1)
    contacts = (disp < 0.002).astype(np.float64)
    # IK (HumanML3D's hip order quirk: left minus right hips, right minus left shoulders).
    across = (g[:, 1] - g[:, 2]) + (g[:, 17] - g[:, 16])
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    fwd = np.cross(np.array([[0, 1, 0]]), across)
    if dataset_exact:
        fwd = gaussian_filter1d(fwd, 20, axis=0, mode="nearest")
    fwd /= np.linalg.norm(fwd, axis=-1, keepdims=True)
    root = between(fwd, np.tile([0.0, 0, 1], (len(fwd), 1)))
    root[0] = [1, 0, 0, 0]
    quats = np.zeros(g.shape[:-1] + (4,))
    quats[:, 0] = root
    for chain in CHAINS:
        acc = root
        for a, b in zip(chain[:-1], chain[1:]):
            bone = g[:, b] - g[:, a]
            bone /= np.linalg.norm(bone, axis=-1, keepdims=True)
            local = mul(inv(acc), between(np.tile(OFFSETS[b], (len(g), 1)), bone))
            quats[:, b] = local
            acc = mul(acc, local)
    flips = np.cumsum((quats[1:] * quats[:-1]).sum(-1) < 0, axis=0) % 2 == 1
    quats[1:][flips] *= -1
    r = quats[:, 0]
    root_vel = rotate(r[1:], g[1:, 0] - g[:-1, 0])
    yaw = np.arcsin(mul(r[1:], inv(r[:-1]))[:, 2:3])
    ric = g.copy()
    ric[..., 0] -= g[:, 0:1, 0]
    ric[..., 2] -= g[:, 0:1, 2]
    ric = rotate(np.repeat(r[:, None], 22, axis=1), ric)
    rot6 = np.concatenate([matrix(quats)[..., 0], matrix(quats)[..., 1]], -1)
    vel = rotate(np.repeat(r[:-1, None], 22, axis=1), g[1:] - g[:-1])
    n = len(g) - 1
    return np.concatenate([yaw, root_vel[:, [0, 2]], ric[:-1, 0, 1:2], ric[:-1, 1:].reshape(n, -1),
                           rot6[:-1, 1:].reshape(n, -1), vel.reshape(n, -1), contacts], -1)


def main(folder):
    joints = np.load(f"{folder}/joints.npy")
    worst = 0.0
    for name, exact in [("dataset", True), ("causal", False)]:
        ours = np.load(f"{folder}/features_{name}.npy").astype(np.float64)
        ref = features(joints, exact)
        err = np.abs(ours - ref).max(axis=0)
        groups = {"root": err[:4].max(), "ric": err[4:67].max(), "rot6d": err[67:193].max(),
                  "vel": err[193:259].max(), "contacts": err[259:].max()}
        print(name, ours.shape, {k: f"{v:.2e}" for k, v in groups.items()})
        worst = max(worst, err.max())
    print("max abs difference", f"{worst:.2e}")
    sys.exit(0 if worst < 1e-4 else 1)


if __name__ == "__main__":
    main(sys.argv[1])
