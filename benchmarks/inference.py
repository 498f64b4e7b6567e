"""Inference of every architecture, NCHW against NHWC (channels_last) memory, side by side.

    python benchmarks/inference.py [--size 128] [--batch 8] [--repeats 3] [--threads 1]

Builds each generator at its default size (and the shipped CurvUNet's first member, when there
is one), then times the same batch both ways in turns, repeat by repeat, so a loaded machine slows
both alike. Prints ms per image for each, their ratio and the largest difference of the outputs.
``Arch.channels_last`` (``srcurvann.inpaint.nets``) is on for the architectures this measures
faster in NHWC; the others fail in NHWC or gain nothing.
"""
from __future__ import annotations

import argparse
import time

import torch

from srcurvann.inpaint.base import shipped_model
from srcurvann.inpaint.nets import ARCHS, build, generator_input


def _time(G, x):
    """Seconds of one call of ``G`` on ``x`` after a warm-up call, and its output."""
    with torch.inference_mode():
        G(x)
        t0 = time.perf_counter()
        y = G(x)
    return time.perf_counter() - t0, (y[0] if isinstance(y, tuple) else y)


def compare(name, G, encoding, size, batch, repeats):
    """One row: ``(name, ms NCHW, ms NHWC or None, ratio, max difference)``."""
    c = 1 if encoding == "scalar" else 3
    g = torch.Generator().manual_seed(0)
    x = torch.rand(batch, c, size, size, generator=g)
    m = torch.zeros(batch, 1, size, size)
    m[..., size // 3:2 * size // 3, size // 3:2 * size // 3] = 1
    inp = generator_input(encoding, x, m, torch.ones_like(m))
    G = G.eval()
    a = b = 0.0
    try:
        for _ in range(repeats):                      # in turns: the machine's load hits both
            G.to(memory_format=torch.contiguous_format)
            s, y1 = _time(G, inp)
            a += s
            G.to(memory_format=torch.channels_last)
            s, y2 = _time(G, inp.contiguous(memory_format=torch.channels_last))
            b += s
    except RuntimeError:                              # e.g. a weight of another rank than 4
        return name, a / repeats / batch * 1e3, None, None, ""
    ms1, ms2 = a / repeats / batch * 1e3, b / repeats / batch * 1e3
    return name, ms1, ms2, ms2 / ms1, f"{(y1 - y2).abs().max().item():.1e}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    a = ap.parse_args(argv)
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    rows = []
    for name, arch in ARCHS.items():
        rows.append(compare(name, build(name, None)[0], arch.encoding, a.size, a.batch, a.repeats)
                    + (arch.channels_last,))
    ship = shipped_model()
    if ship is not None:
        from srcurvann.inpaint import load_model

        inp = load_model(ship, device="cpu")
        net = getattr(inp, "members", [inp])[0]
        rows.append(compare("shipped", net.G, "scalar", a.size, a.batch, a.repeats)
                    + (ARCHS["curvunet"].channels_last,))
    print(f"{a.size}x{a.size}, batch {a.batch}, {a.threads} thread(s), {a.repeats} repeats")
    print(f"{'network':<10}{'NCHW ms':>9}{'NHWC ms':>9}{'ratio':>7}  {'max diff':<12}channels_last")
    for name, ms1, ms2, r, d, on in rows:
        nhwc = f"{ms2:9.1f}{r:7.2f}" if ms2 is not None else f"{'fails':>9}{'':>7}"
        print(f"{name:<10}{ms1:9.1f}{nhwc}  {d:<12}{on}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
