#!/usr/bin/python3
"""Compensating 10^7 samples from Python against the same C++ batch path timed inside the
module, in the same run: the ratio is the Python module's overhead.

usage: PYTHONPATH=build/python bench/python_compensate_bench.py [SAMPLES] [THREADS]
"""
import json
import sys
import time

import numpy as np

import xmrsim

n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 10_000_000
threads = int(sys.argv[2]) if len(sys.argv) > 2 else 1
params = xmrsim.Params.from_json(json.dumps({
    "format": "xmrsim-lagging-domain", "version": "0.2.0", "unit": "deg", "period": 360.0,
    "domains": 5, "phi": [5.0, 10.0, 15.0, 20.0, 25.0], "w": [0.01, 0.008, 0.006, 0.004, 0.002],
    "length": 50.0, "mode": "feed_output", "model_input": "output"}))
rng = np.random.default_rng(1)
y = np.mod(np.cumsum(rng.normal(0.0, 0.5, n)), 360.0)
py_s, out_s, core_s, batch_s = [], [], [], []
buffers = (np.zeros(n), np.zeros(n))  # allocated and touched, as the C++ timings' buffers
for _ in range(5):
    t0 = time.perf_counter()
    xmrsim.compensate(params, y, threads=threads)
    py_s.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    xmrsim.compensate(params, y, threads=threads, out=buffers)
    out_s.append(time.perf_counter() - t0)
    core_s.append(xmrsim._core._time_batch(params, y, threads, "core"))
    batch_s.append(xmrsim._core._time_batch(params, y, threads, "batch"))
py, pyo, core, batch = min(py_s), min(out_s), min(core_s), min(batch_s)
print(f"{n} samples, {threads} thread(s), best of 5:\n"
      f"  Python compensate (y_comp, e_hat), new arrays:  {py * 1e3:.1f} ms ({n / py / 1e6:.0f} M/s)\n"
      f"  Python compensate into out= buffers:           {pyo * 1e3:.1f} ms\n"
      f"  C++ compensate core (y_comp, e_hat), buffers:  {core * 1e3:.1f} ms; "
      f"Python / core = {py / core:.2f} (out=: {pyo / core:.2f})\n"
      f"  C++ batch path alone (y_comp only):            {batch * 1e3:.1f} ms; "
      f"Python / batch = {py / batch:.2f} (out=: {pyo / batch:.2f})")
