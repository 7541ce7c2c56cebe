#!/usr/bin/env python3
"""The peer of `cargo bench -p synergy --bench epoch`: the same CVAE and loss in PyTorch.

Same architecture (encoder [x W_x + c W_c + b] -> tanh -> hidden tanh layers -> mu, logvar;
decoder mirrored with a sigmoid output), same loss (MSE + w_KL KL + w_Dz D_z + w_Cz C_z, pair
term in the expanded form), Adam, full batch, float32, on synthetic data of the same size.
Prints one JSON object: {"threads": T, "rows": [{"d", "dz", "variant", "ms_per_epoch"}]}.
"""
import json
import sys
import time

import torch


def make_model(d, c, dz, hidden):
    layers = {}
    layers["enc_x"] = torch.nn.Linear(d, hidden[0])
    layers["enc_c"] = torch.nn.Linear(c, hidden[0], bias=False)
    layers["enc_h"] = torch.nn.ModuleList(
        [torch.nn.Linear(a, b) for a, b in zip(hidden[:-1], hidden[1:])])
    layers["mu"] = torch.nn.Linear(hidden[-1], dz)
    layers["logvar"] = torch.nn.Linear(hidden[-1], dz)
    layers["dec_z"] = torch.nn.Linear(dz, hidden[-1])
    layers["dec_c"] = torch.nn.Linear(c, hidden[-1], bias=False)
    rev = hidden[::-1]
    layers["dec_h"] = torch.nn.ModuleList(
        [torch.nn.Linear(a, b) for a, b in zip(rev[:-1], rev[1:])])
    layers["out"] = torch.nn.Linear(hidden[0], d)
    return torch.nn.ModuleDict(layers)


def loss_fn(m, x, c, eps, dist, mask, dist_centre, g, w):
    h = torch.tanh(m["enc_x"](x) + m["enc_c"](c))
    for layer in m["enc_h"]:
        h = torch.tanh(layer(h))
    mu, logvar = m["mu"](h), m["logvar"](h)
    z = mu + torch.exp(0.5 * logvar) * eps
    h = torch.tanh(m["dec_z"](z) + m["dec_c"](c))
    for layer in m["dec_h"]:
        h = torch.tanh(layer(h))
    x_hat = torch.sigmoid(m["out"](h))
    loss = ((x_hat - x) ** 2).mean()
    n = x.shape[0]
    kl = 0.5 * (torch.exp(logvar) + mu ** 2 - logvar - 1.0).sum() / n
    loss = loss + w[0] * kl
    if w[1] != 0.0:
        mg = mu @ g
        q = (mg * mu).sum(1)
        g2 = torch.relu(q[:, None] + q[None, :] - 2.0 * (mg @ mu.T)) + 1e-10
        err = ((torch.sqrt(g2) - dist) ** 2 * mask).sum() / (n * (n - 1) / 2)
        loss = loss + w[1] * err
    if w[2] != 0.0:
        diff = mu - mu.mean(0, keepdim=True)
        gc = torch.sqrt(torch.relu(((diff @ g) * diff).sum(1)) + 1e-10)
        loss = loss + w[2] * ((gc - dist_centre) ** 2).mean()
    return loss


def bench(d, dz, variant, n=536, c=20, hidden=(64, 64), epochs=50, warmup=5):
    torch.manual_seed(0)
    x = torch.rand(n, d)
    c_idx = torch.arange(n) % c
    cond = torch.nn.functional.one_hot(c_idx, c).float()
    dist = torch.cdist(x, x)
    mask = torch.triu(torch.ones(n, n), diagonal=1)
    dist_centre = (x - x.mean(0)).norm(dim=1)
    g = torch.eye(dz)
    w = (1e-3, 1.0, 1.0) if variant == "metric" else (1e-3, 0.0, 0.0)
    m = make_model(d, c, dz, list(hidden))
    opt = torch.optim.Adam(m.parameters(), lr=3e-3)
    for i in range(warmup + epochs):
        if i == warmup:
            start = time.perf_counter()
        eps = torch.randn(n, dz)
        opt.zero_grad()
        loss = loss_fn(m, x, cond, eps, dist, mask, dist_centre, g, w)
        loss.backward()
        opt.step()
    return (time.perf_counter() - start) / epochs * 1000.0


def main():
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    torch.set_num_threads(threads)
    rows = []
    for d in (9, 21):
        for dz in (2, 9):
            for variant in ("plain", "metric"):
                rows.append({"d": d, "dz": dz, "variant": variant,
                             "ms_per_epoch": bench(d, dz, variant)})
    print(json.dumps({"threads": threads, "torch": torch.__version__, "rows": rows}))


if __name__ == "__main__":
    main()
