#!/usr/bin/env python3
"""popengine's GA as the vectorised array program a Python user writes: NumPy, or PyTorch on the CPU where it is
installed. Truncation to the best half (argpartition), random pairs of survivors with replacement, both children
blended with b drawn per gene, each gene redrawn in [-m, m] with probability `mutation`, the same whole-motion cost
(the running pose by a cumulative sum over frames, the mean absolute error against the originals).

    array_peer.py DATA N GENERATIONS [--engine numpy|torch] [--mutation 0.05] [--seed 1]

DATA is the problem as popengine_throughput writes it: the transforms T, the genes G, the gene range m, then T
start values and G originals, whitespace-separated. Prints the generation loop's children per second (the caller times the whole process).
"""
import argparse
import sys
import time


def numpy_ga(start, original, m, n, generations, mutation, seed):
    import numpy as np

    rng = np.random.default_rng(seed)
    t_count = start.size
    frames = original.size // t_count
    start = start.astype(np.float32)
    original = original.astype(np.float32).reshape(frames, t_count)

    def costs_of(genes):
        learnt = np.cumsum(genes.reshape(-1, frames, t_count), axis=1) + start
        return np.abs(learnt - original).mean(axis=(1, 2))

    genes = rng.uniform(-m, m, size=(n, frames * t_count)).astype(np.float32)
    costs = costs_of(genes)
    kept = n // 2
    pairs = (n - kept + 1) // 2
    loop_started = time.perf_counter()
    for _ in range(generations):
        order = np.argpartition(costs, kept)
        survivors, dropped = order[:kept], order[kept:]
        fathers = genes[survivors[rng.integers(kept, size=pairs)]]
        mothers = genes[survivors[rng.integers(kept, size=pairs)]]
        b = rng.random(fathers.shape, dtype=np.float32)
        children = np.concatenate((b * fathers + (1 - b) * mothers, b * mothers + (1 - b) * fathers))[: dropped.size]
        mutates = rng.random(children.shape, dtype=np.float32) < mutation
        children[mutates] = rng.uniform(-m, m, size=int(mutates.sum())).astype(np.float32)
        genes[dropped] = children
        costs[dropped] = costs_of(children)
    return time.perf_counter() - loop_started, generations * (n - kept)


def torch_ga(start, original, m, n, generations, mutation, seed):
    import torch

    generator = torch.Generator().manual_seed(seed)
    t_count = start.size
    frames = original.size // t_count
    start = torch.tensor(start, dtype=torch.float32)
    original = torch.tensor(original, dtype=torch.float32).reshape(frames, t_count)

    def costs_of(genes):
        learnt = torch.cumsum(genes.reshape(-1, frames, t_count), dim=1) + start
        return (learnt - original).abs().mean(dim=(1, 2))

    genes = (torch.rand(n, frames * t_count, generator=generator) * 2 - 1) * m
    costs = costs_of(genes)
    kept = n // 2
    pairs = (n - kept + 1) // 2
    loop_started = time.perf_counter()
    for _ in range(generations):
        order = torch.topk(costs, kept, largest=False).indices
        dropped_mask = torch.ones(n, dtype=torch.bool)
        dropped_mask[order] = False
        dropped = dropped_mask.nonzero().squeeze(1)
        fathers = genes[order[torch.randint(kept, (pairs,), generator=generator)]]
        mothers = genes[order[torch.randint(kept, (pairs,), generator=generator)]]
        b = torch.rand(fathers.shape, generator=generator)
        children = torch.cat((b * fathers + (1 - b) * mothers, b * mothers + (1 - b) * fathers))[: dropped.numel()]
        mutates = torch.rand(children.shape, generator=generator) < mutation
        children[mutates] = (torch.rand(int(mutates.sum()), generator=generator) * 2 - 1) * m
        genes[dropped] = children
        costs[dropped] = costs_of(children)
    return time.perf_counter() - loop_started, generations * (n - kept)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("data")
    parser.add_argument("population", type=int)
    parser.add_argument("generations", type=int)
    parser.add_argument("--engine", choices=("numpy", "torch"), default="numpy")
    parser.add_argument("--mutation", type=float, default=0.05)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    import numpy as np

    with open(args.data) as data:
        values = data.read().split()
    t_count, g_count, m = int(values[0]), int(values[1]), float(values[2])
    start = np.array(values[3 : 3 + t_count], dtype=np.float64)
    original = np.array(values[3 + t_count : 3 + t_count + g_count], dtype=np.float64)
    run = numpy_ga if args.engine == "numpy" else torch_ga
    loop_seconds, children = run(start, original, m, args.population, args.generations, args.mutation, args.seed)
    print(f"{children / loop_seconds:.6g}")


if __name__ == "__main__":
    sys.exit(main())
