#!/usr/bin/env python3
"""Trains the neural denoiser's U-Net on tests/denoiser/generate.py's renders
and writes its weights (shaders/denoise/unet.vkwn by default).

    python3 tests/denoiser/train.py --data /tmp/denoise-data --minutes 30

The network, its input features and the weight file's format are those of
src/render/neural.rs (and shaders/denoise/neural_*.comp); docs/denoising.md
says what each is. Training: random 64 x 64 crops (flipped and rotated),
batch 16, Adam (lr 2e-3, cosine decay to 1e-5), loss L1 on log(1 + x) of the
denoised and the target colour plus L1 of their image gradients, over the
pixels the denoiser filters. Deterministic for a --seed on one thread count.
"""

import argparse
import glob
import math
import os
import random
import struct
import sys
import time

import numpy as np
import OpenEXR
import torch
import torch.nn as nn
import torch.nn.functional as F

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

# Smallest albedo the colour is divided by (neural.rs: MIN_ALBEDO).
MIN_ALBEDO = 0.02
LUM = (0.2126, 0.7152, 0.0722)
# The U-Net's levels: channels at full, 1/2, 1/4 and 1/8 resolution
# (neural.rs: LEVELS).
LEVELS = (16, 32, 48, 64)
FEATURES = 11
# Weight of the loss's energy term (loss_fn).
ENERGY = 0.5
# The share of crops given a random albedo texture (retexture).
RETEXTURE = 0.5


def read_rgb(path):
    with OpenEXR.File(path) as f:
        ch = f.channels()
        if "RGB" in ch:
            a = np.asarray(ch["RGB"].pixels, dtype=np.float32)
        else:
            a = np.stack([np.asarray(ch[c].pixels, dtype=np.float32) for c in "RGB"], -1)
    return a[..., :3]


def features(color, spp, albedo, normal, moments):
    """(11, h, w) input features and the (h, w) mask of filtered pixels, as
    shaders/denoise/neural_input.comp computes them."""
    ad = np.maximum(albedo, MIN_ALBEDO)
    f = np.zeros((FEATURES,) + color.shape[:2], np.float32)
    f[0:3] = np.log1p(np.maximum(color, 0.0) / ad).transpose(2, 0, 1)
    f[3:6] = albedo.transpose(2, 0, 1)
    f[6:9] = normal.transpose(2, 0, 1)
    var = np.maximum(moments[..., 1] - moments[..., 0] ** 2, 0.0)
    la = np.maximum(albedo @ np.array(LUM, np.float32), MIN_ALBEDO)
    f[9] = np.log1p(np.sqrt(var / max(spp, 1)) / la)
    f[10] = moments[..., 2]
    covered = np.linalg.norm(normal, axis=-1) > 0.0
    mask = covered & (moments[..., 2] <= 0.0)
    return f, mask


class UNet(nn.Module):
    """Encoder: two 3x3 convolutions (ReLU) per level, 2x2 max-pool between;
    decoder: nearest upsampling, concatenation [skip, upsampled], two 3x3
    convolutions per level, one at full resolution, then a 3x3 convolution
    to 3 channels added to the input's log colour. Every convolution has
    zero padding 1. The order of `self.convs` is the weight file's."""

    def __init__(self):
        super().__init__()
        c0, c1, c2, c3 = LEVELS
        spec = [
            (FEATURES, c0), (c0, c0),          # enc0
            (c0, c1), (c1, c1),                # enc1
            (c1, c2), (c2, c2),                # enc2
            (c2, c3), (c3, c3),                # bottleneck
            (c2 + c3, c2), (c2, c2),           # dec2
            (c1 + c2, c1), (c1, c1),           # dec1
            (c0 + c1, c0),                     # dec0
            (c0, 3),                           # out
        ]
        self.convs = nn.ModuleList(nn.Conv2d(i, o, 3, padding=1) for i, o in spec)

    def forward(self, x):
        c = self.convs
        r = F.relu
        up = lambda t, like: F.interpolate(t, scale_factor=2, mode="nearest")[..., :like.shape[2], :like.shape[3]]
        pool = lambda t: F.max_pool2d(t, 2, ceil_mode=True)
        s0 = r(c[1](r(c[0](x))))
        s1 = r(c[3](r(c[2](pool(s0)))))
        s2 = r(c[5](r(c[4](pool(s1)))))
        b = r(c[7](r(c[6](pool(s2)))))
        d2 = r(c[9](r(c[8](torch.cat([s2, up(b, s2)], 1)))))
        d1 = r(c[11](r(c[10](torch.cat([s1, up(d2, s1)], 1)))))
        d0 = r(c[12](torch.cat([s0, up(d1, s0)], 1)))
        return x[:, 0:3] + c[13](d0)


def denoised(net_out, x):
    """Denoised linear colour from the network's log illumination."""
    ad = torch.clamp(x[:, 3:6], min=MIN_ALBEDO)
    return torch.expm1(torch.clamp(net_out, min=0.0)) * ad


def load(data):
    samples = []
    for ref in sorted(glob.glob(os.path.join(data, "*_ref.exr"))):
        stem = ref[: -len("_ref.exr")]
        target = read_rgb(ref)
        for noisy in sorted(glob.glob(stem + "_*.exr")):
            tail = noisy[len(stem) + 1:-4]
            if not tail.isdigit():
                continue
            spp = int(tail)
            base = noisy[:-4]
            f, mask = features(read_rgb(noisy), spp, read_rgb(base + ".albedo.exr"),
                               read_rgb(base + ".normal.exr"), read_rgb(base + ".moments.exr"))
            samples.append((torch.from_numpy(f), torch.from_numpy(target.transpose(2, 0, 1).copy()),
                            torch.from_numpy(mask), spp))
    return samples


def retexture(x, t, m, rng):
    """Gives the crop a random albedo texture (a checker or stripes of two
    random colours, cells 1 to 12 pixels, at a random angle) where the
    denoiser filters: the input's log illumination and noise level, which
    are divided by the albedo, stay as they are, the albedo features
    change, and the target is multiplied by the new albedo over the old.
    The rooms' textures are procedural marble; this teaches the network
    that a hard albedo edge says nothing about the illumination."""
    h, w = m.shape
    yy, xx = torch.meshgrid(torch.arange(h, dtype=torch.float32),
                            torch.arange(w, dtype=torch.float32), indexing="ij")
    ang = rng.uniform(0, math.pi)
    u = xx * math.cos(ang) + yy * math.sin(ang)
    v = -xx * math.sin(ang) + yy * math.cos(ang)
    cell = rng.uniform(1.0, 12.0)
    if rng.random() < 0.5:
        sel = ((torch.floor(u / cell) + torch.floor(v / cell)) % 2).bool()
    else:
        sel = (torch.floor(u / cell) % 2).bool()
    c0 = torch.tensor([rng.uniform(0.02, 0.95) for _ in range(3)]).view(3, 1, 1)
    c1 = torch.tensor([rng.uniform(0.02, 0.95) for _ in range(3)]).view(3, 1, 1)
    new = torch.where(sel, c1, c0)
    old = x[3:6]
    keep = ~m.bool()
    new = torch.where(keep, old, new)
    x = x.clone()
    x[3:6] = new
    scale = torch.clamp(new, min=MIN_ALBEDO) / torch.clamp(old, min=MIN_ALBEDO)
    return x, t * scale


def batch(samples, rng, n, crop):
    xs, ts, ms = [], [], []
    for _ in range(n):
        f, t, m, _ = samples[rng.randrange(len(samples))]
        h, w = m.shape
        y0, x0 = rng.randrange(h - crop + 1), rng.randrange(w - crop + 1)
        sl = (slice(y0, y0 + crop), slice(x0, x0 + crop))
        x, tt, mm = f[:, sl[0], sl[1]], t[:, sl[0], sl[1]], m[sl[0], sl[1]]
        if rng.random() < RETEXTURE:
            x, tt = retexture(x, tt, mm, rng)
        k = rng.randrange(4)
        x, tt, mm = (torch.rot90(v, k, (-2, -1)) for v in (x, tt, mm))
        if rng.random() < 0.5:
            x, tt, mm = (torch.flip(v, (-1,)) for v in (x, tt, mm))
        xs.append(x), ts.append(tt), ms.append(mm)
    return torch.stack(xs), torch.stack(ts), torch.stack(ms).unsqueeze(1).float()


def loss_fn(out, x, target, mask):
    lin = denoised(out, x)
    tl = torch.clamp(target, min=0.0)
    d = torch.log1p(lin)
    t = torch.log1p(tl)
    l1 = (torch.abs(d - t) * mask).sum() / (3 * mask.sum() + 1)
    # Energy: the relative L1 of 8 x 8 block means in linear space, so that
    # the log-space terms (which favour the median, darker than the mean of
    # a noisy neighbourhood) cannot buy sharpness with a tint or a bias.
    pm = F.avg_pool2d(mask, 8)
    pd = F.avg_pool2d(lin * mask, 8)
    pt = F.avg_pool2d(tl * mask, 8)
    le = ((torch.abs(pd - pt) / (pt + 0.01 * pm + 1e-4)) * (pm > 0.5)).sum() / (3 * (pm > 0.5).sum() + 1)
    gx = lambda v: v[..., :, 1:] - v[..., :, :-1]
    gy = lambda v: v[..., 1:, :] - v[..., :-1, :]
    mx = mask[..., :, 1:] * mask[..., :, :-1]
    my = mask[..., 1:, :] * mask[..., :-1, :]
    lg = ((torch.abs(gx(d) - gx(t)) * mx).sum() / (3 * mx.sum() + 1)
          + (torch.abs(gy(d) - gy(t)) * my).sum() / (3 * my.sum() + 1))
    return l1 + 0.5 * lg + ENERGY * le


def read_weights(net, path):
    """Loads a weight file written by write_weights into `net`."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:4] == b"VKWN", f"{path}: not a vkwave weight file"
    at = 12
    for c in net.convs:
        i, o, k = struct.unpack_from("<III", data, at)
        at += 12
        n = o * i * k * k
        w = np.frombuffer(data, "<f4", n, at).reshape(o, i, k, k)
        at += 4 * n
        b = np.frombuffer(data, "<f4", o, at)
        at += 4 * o
        with torch.no_grad():
            c.weight.copy_(torch.from_numpy(w.copy()))
            c.bias.copy_(torch.from_numpy(b.copy()))


def write_weights(net, path):
    """The weight file: b"VKWN", u32 version 1, u32 layer count, then per
    layer u32 in, u32 out, u32 kernel size and f32 weights (out, in, ky, kx)
    followed by f32 biases (out), all little-endian."""
    convs = list(net.convs)
    with open(path + ".tmp", "wb") as f:
        f.write(b"VKWN" + struct.pack("<II", 1, len(convs)))
        for c in convs:
            w = c.weight.detach().cpu().numpy().astype("<f4")
            b = c.bias.detach().cpu().numpy().astype("<f4")
            f.write(struct.pack("<III", w.shape[1], w.shape[0], w.shape[2]))
            f.write(w.tobytes()), f.write(b.tobytes())
    os.replace(path + ".tmp", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", default=os.path.join(ROOT, "shaders", "denoise", "unet.vkwn"))
    ap.add_argument("--minutes", type=float, default=30.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--crop", type=int, default=64)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--init", help="start from this weight file (fine-tuning)")
    args = ap.parse_args()
    torch.manual_seed(args.seed)
    rng = random.Random(args.seed)
    samples = load(args.data)
    if not samples:
        sys.exit(f"no training pairs in {args.data} (run generate.py)")
    print(f"{len(samples)} pairs from {args.data}", file=sys.stderr)
    net = UNet()
    if args.init:
        read_weights(net, args.init)
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    t0, step, budget, avg = time.time(), 0, args.minutes * 60, None
    while True:
        frac = (time.time() - t0) / budget
        if frac >= 1:
            break
        for g in opt.param_groups:
            g["lr"] = 1e-5 + (args.lr - 1e-5) * 0.5 * (1 + math.cos(math.pi * frac))
        x, t, m = batch(samples, rng, args.batch, args.crop)
        loss = loss_fn(net(x), x, t, m)
        opt.zero_grad()
        loss.backward()
        opt.step()
        avg = loss.item() if avg is None else 0.98 * avg + 0.02 * loss.item()
        step += 1
        if step % 100 == 0:
            print(f"step {step} ({time.time() - t0:.0f} s): loss {avg:.4f}", file=sys.stderr)
            write_weights(net, args.out)
    write_weights(net, args.out)
    print(f"{step} steps in {time.time() - t0:.0f} s; wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
