#!/usr/bin/env python3
"""Seconds per training step (one D + one G update, train.py's own train_step)
at each size, fp32 against bf16 autocast, interleaved (fp32, bf16, fp32, ...)
so both see the same load on a shared machine. Reports the median and the
minimum wall time, and CPU seconds, per configuration. train_step lives in
p2p/model.py.

    training/pix2pix/.venv/bin/python training/pix2pix/bench_steps.py --sizes 256,512 --reps 6
"""

import argparse
import statistics
import time

import torch

from p2p.model import train_step
from p2p.networks import DEFAULT_INNER_MULT, PatchDiscriminator, build_generator, init_weights


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="256,512")
    ap.add_argument("--reps", type=int, default=6, help="timed steps per configuration (after 2 warm-up steps)")
    ap.add_argument("--batch-size", type=int, default=1)
    ap.add_argument("--ngf", type=int, default=32)
    ap.add_argument("--inner-mult", type=int, default=DEFAULT_INNER_MULT)
    ap.add_argument("--upsample", default="nearest")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--lambda-gan", type=float, default=1.0, help="0: L1 only, no discriminator")
    a = ap.parse_args()
    dev = torch.device(a.device)
    print(f"batch {a.batch_size}, ngf {a.ngf}, inner_mult {a.inner_mult}, upsample {a.upsample}, lambda_gan {a.lambda_gan}, device {dev}, torch threads "
          f"{torch.get_num_threads()}")
    for size in (int(s) for s in a.sizes.split(",")):
        torch.manual_seed(0)
        nets = {}
        for prec in ("fp32", "bf16"):
            G = build_generator({"num_downs": 7, "ngf": a.ngf, "dropout": True, "upsample": a.upsample,
                                 "inner_mult": a.inner_mult}).to(dev)
            Dn = PatchDiscriminator(6, 64).to(dev)
            init_weights(G)
            init_weights(Dn)
            opts = [torch.optim.Adam(n.parameters(), lr=2e-4, betas=(0.5, 0.999)) for n in (G, Dn)]
            nets[prec] = (G, Dn, *opts, dict(device_type=dev.type, dtype=torch.bfloat16, enabled=prec == "bf16"))
        x = torch.rand(a.batch_size, 3, size, size, device=dev) * 2 - 1
        y = torch.rand(a.batch_size, 3, size, size, device=dev) * 2 - 1
        wall = {p: [] for p in nets}
        cpu = {p: [] for p in nets}
        for r in range(a.reps + 2):
            for prec, (G, Dn, og, od, amp) in nets.items():
                if dev.type == "cuda":
                    torch.cuda.synchronize()
                t0, c0 = time.perf_counter(), time.process_time()
                train_step(G, Dn, og, od, x, y, amp, 100.0, a.lambda_gan)  # .item() inside synchronises
                if r >= 2:
                    wall[prec].append(time.perf_counter() - t0)
                    cpu[prec].append(time.process_time() - c0)
        med = {p: statistics.median(v) for p, v in wall.items()}
        for p in nets:
            print(f"size {size} {p}: wall median {med[p]:.3f} s/step (min {min(wall[p]):.3f}), "
                  f"CPU median {statistics.median(cpu[p]):.3f} s/step (n={a.reps})")
        print(f"size {size}: bf16 speed-up {med['fp32'] / med['bf16']:.2f}x (median wall)")


if __name__ == "__main__":
    main()
