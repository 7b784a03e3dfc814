#!/usr/bin/env python3
"""The Python call's overhead against the C++ whole shade, on the same inputs.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_overhead.py [--size 512] [--lights 64]

Each round times, one after the other in this process: the C++ whole shade (Context::shade
of a G-buffer already in the library's planes, timed in C++: phongcl._phongcl._time_whole_shade)
and the Python call as a user makes it, input copies counted: phongcl.GBuffer(...) from the
numpy arrays, then Context.shade (the image wrapped as an array), both with the shade's
statistics (the default) and both without. Rounds alternate so that both see the same
machine; the figure is the median of the rounds' ratios. Not a test (docs/python.md quotes
its output).
"""

import argparse
import json
import statistics
import time

import numpy as np

import phongcl
from phongcl import _phongcl


def inputs(size, lights, dtype):
    """A bumpy floor seen from above, one material, `lights` point lights over it."""
    rng = np.random.default_rng(1)
    y, x = np.mgrid[0:size, 0:size] / (size / 8.0) - 4
    height = 0.2 * np.sin(2 * x) * np.cos(3 * y)
    positions = np.stack([x, y, height], axis=-1)
    normals = np.stack([-0.4 * np.cos(2 * x) * np.cos(3 * y), 0.6 * np.sin(2 * x) * np.sin(3 * y),
                        np.ones_like(x)], axis=-1)
    normals /= np.linalg.norm(normals, axis=-1, keepdims=True)
    material = np.zeros((size, size), dtype=np.int32)
    scene = phongcl.Scene({
        "observer": [0, -2, 6],
        "materials": [{"ambient": [0.05, 0.05, 0.05], "diffuse": [0.6, 0.3, 0.2],
                       "specular": [0.4, 0.4, 0.4], "shininess": 24.5}],
        "lights": [{"position": [float(v) for v in rng.uniform([-4, -4, 0.5], [4, 4, 3])],
                    "intensity": [2.0 / lights] * 3} for _ in range(lights)],
    })
    return positions.astype(dtype), normals.astype(dtype), material, scene


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--lights", type=int, default=64)
    parser.add_argument("--mode", default="precise")
    parser.add_argument("--rounds", type=int, default=40)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args()

    context = phongcl.Context()
    results = {}
    for dtype in (np.float32, np.float64):
        positions, normals, material, scene = inputs(args.size, args.lights, dtype)
        gbuffer = phongcl.GBuffer(positions, normals, material)
        context.shade(gbuffer, scene, mode=args.mode)  # builds the program once
        for stats in (True, False):
            cpp, python = [], []
            for _ in range(args.rounds):
                cpp += _phongcl._time_whole_shade(context, gbuffer, scene, args.mode, 1, stats)
                start = time.perf_counter()
                image = context.shade(phongcl.GBuffer(positions, normals, material), scene,
                                      mode=args.mode, stats=stats).image
                python.append(time.perf_counter() - start)
                del image
            start = time.perf_counter()
            for _ in range(args.rounds):
                phongcl.GBuffer(positions, normals, material)
            copy = (time.perf_counter() - start) / args.rounds
            ratios = [p / c for p, c in zip(python, cpp)]
            results[f"{np.dtype(dtype).name}, stats={stats}"] = {
                "cpp_whole_shade_ms": 1e3 * statistics.median(cpp),
                "python_call_ms": 1e3 * statistics.median(python),
                "input_copy_ms": 1e3 * copy,
                "overhead_percent": 100 * (statistics.median(ratios) - 1),
            }
    device = context.device
    report = {"size": args.size, "lights": args.lights, "mode": args.mode, "rounds": args.rounds,
              "device": device.name, "inputs": results}
    if args.json:
        print(json.dumps(report))
        return
    print(f"{args.size}x{args.size} x {args.lights} lights, mode {args.mode}, {args.rounds} "
          f"rounds, device {device.name}")
    print(f"{'inputs':20} {'C++ shade ms':>13} {'Python ms':>10} {'copy ms':>8} {'overhead':>9}")
    for name, r in results.items():
        print(f"{name:20} {r['cpp_whole_shade_ms']:13.2f} {r['python_call_ms']:10.2f} "
              f"{r['input_copy_ms']:8.2f} {r['overhead_percent']:8.1f}%")


if __name__ == "__main__":
    main()
