"""Two more freedoms for the edge model of src/detect/profile.rs (its radial part, as rim_oracle.py: outside
1, u; inside R, R x, T, T x, on luminance), tried on one sector's pixels of a rendered drop and on "oracle"
pixels made from the exact radiance along the sector's central normal (no variation along the rim):

- a step of the world inside the rim: a Heaviside at a depth d below the edge (d scanned 0.05-1.15 px) with
  its own level, the model's answer to a scene whose bright edge lies a fraction of a pixel inside the rim;
- Huber's loss instead of least squares (scale 1.4826 MAD of the least-squares fit's residuals, k 1.345 and
  0.5, eight reweightings per offset), its answer to structure along the rim (glints, lights).

    WORLD=night RADIUS=100 THETA=264.4 cargo test --release --test suite refine::rim_profile -- --ignored \
        --nocapture | grep '^exact\\|^pixel' > /tmp/rp.txt
    python3 docs/experiments/rim_step.py /tmp/rp.txt 264.4 100

Session 17 (issue 10), best offset e from the exact silhouette, px (least squares | with the step | Huber
k 1.345), real pixels / oracle pixels:
night 100 px 16.9 deg: -0.12 | -0.45 | +0.09 / -0.02 | +0.10 | +0.00; night 100 px 264.4 deg: -0.29 | -0.32 |
-0.30 / -0.27 | -0.22 | -0.27; courtyard 100 px 50.6 deg: -0.02 | -0.46 | -0.09 / -0.25 | -0.22 | -0.24;
forest 40 px 118.1 deg: -0.33 | -0.45 | -0.24 / +0.20 | -0.04 | +0.13. Neither brings the edge to the silhouette where the exact radiance
itself has it inside (night 264.4 deg, courtyard 50.6 deg); neither was carried into the Rust model.
"""
import numpy as np
import sys

fn, theta, r = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
N_IOR = 1.333
ex, px = [], []
for line in open(fn):
    a = line.split()
    (ex if a[0] == "exact" else px).append((float(a[2]), float(a[3])))
ex, px = np.array(ex), np.array(px)
th = np.radians(theta)
wx, wy = abs(np.cos(th)), abs(np.sin(th))
g = (np.arange(24) + 0.5) / 24 - 0.5
OX, OY = np.meshgrid(g, g)
off = (OX * wx + OY * wy).ravel()  # t over the pixel's square


def fresnel(s):
    ci = np.sqrt(np.clip(1 - s * s, 0, 1))
    ct = np.sqrt(1 - s * s / N_IOR**2)
    rs = ((ci - N_IOR * ct) / (ci + N_IOR * ct)) ** 2
    rp = ((ct - N_IOR * ci) / (ct + N_IOR * ci)) ** 2
    return 0.5 * (rs + rp), 0.5 * ((1 - rs) ** 2 + (1 - rp) ** 2), ci


def basis(t, e, step=None):
    u = (t[:, None] + off[None, :] - e).ravel()
    out = u >= 0
    R, T, x = fresnel(np.clip(1 + np.minimum(u, 0) / r, 0, 1))
    f = [np.where(out, 1.0, R), np.where(out, u, 0.0), np.where(out, 0, R * x), np.where(out, 0, T),
         np.where(out, 0, T * x)]
    if step is not None:
        f.append((u < -step).astype(float))
    return np.array(f).reshape(len(f), len(t), -1).mean(axis=2).T


def rss(A, v):
    c = np.linalg.lstsq(A, v, rcond=None)[0]
    return np.sum((A @ c - v) ** 2)


def huber(A, v, scale, k):
    w = np.ones(len(v))
    for _ in range(8):
        sw = np.sqrt(w)
        c = np.linalg.lstsq(A * sw[:, None], v * sw, rcond=None)[0]
        z = (v - A @ c) / scale
        w = np.where(np.abs(z) <= k, 1.0, k / np.maximum(np.abs(z), 1e-12))
    a = np.abs(z)
    return np.sum(np.where(a <= k, 0.5 * z * z, k * a - 0.5 * k * k))


sel = (px[:, 0] > -1.5) & (px[:, 0] < 2.5)
t, real = px[sel, 0], px[sel, 1]
oracle = np.nanmean(np.interp(t[:, None] + off[None, :], ex[:, 0], ex[:, 1], left=np.nan), axis=1)
es = np.arange(-0.6, 0.6001, 0.01)
for name, v in [("real", real), ("oracle", oracle)]:
    plain = [rss(basis(t, e), v) for e in es]
    e0 = es[int(np.argmin(plain))]
    stepped = [(rss(basis(t, e, d), v), e, d) for e in es for d in np.arange(0.05, 1.2, 0.05)]
    _, e1, d1 = min(stepped)
    resid = v - basis(t, e0) @ np.linalg.lstsq(basis(t, e0), v, rcond=None)[0]
    scale = max(1.4826 * np.median(np.abs(resid - np.median(resid))), 1e-6)
    line = f"{name}: least squares e {e0:+.2f}; with a step e {e1:+.2f} (d {d1:.2f})"
    for k in (1.345, 0.5):
        e2 = es[int(np.argmin([huber(basis(t, e), v, scale, k) for e in es]))]
        line += f"; Huber k {k} e {e2:+.2f}"
    print(line)
