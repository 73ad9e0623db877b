#!/usr/bin/env python3
"""The speed tables of the documentation, rewritten from the benchmarks (Google Benchmark, bench/)
on the machine that runs this script:

  docs/firmware.md  batch-speed   build/bench/batch_bench: ns per sample of each path, and the
                                  ratios BM_RatioToStream times back to back
  docs/sweeps.md    sweep-speed   build/bench/sweep_bench: points per second for 1 and 2 ranks
                                  x 1 and 2 threads, and the ratio to 1 x 1 in the same run

Timings depend on the machine and on what else runs on it, so no test compares them; each part
names the processor count and clock it was measured with. Every ratio is taken within one run.

usage: bench_numbers.py BUILD_DIR SOURCE_DIR [--only batch|sweep]
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import doc_parts  # noqa: E402  (tools/: the generated parts of a page)


def bench(build, name, *args):
    out = subprocess.run([os.path.join(build, "bench", name), "--benchmark_format=json", *args],
                         capture_output=True, text=True, check=True).stdout
    j = json.loads(out)
    runs = {b["name"]: b for b in j["benchmarks"] if b.get("run_type") != "aggregate"
            and "error_occurred" not in b}
    return j["context"], runs


def machine(context):
    return f"{context['num_cpus']} CPUs at {context['mhz_per_cpu']} MHz"


def batch_speed(build):
    context, b = bench(build, "batch_bench", "--benchmark_min_time=1")
    ns = lambda name: f"{b[name]['ns_per_sample'] * 1e9:.2f}" if name in b else "-"  # s -> ns
    kernels = {0: "baseline kernels (SSE2)", 1: "AVX2", 2: "AVX-512"}
    rows = [("plain stream (reads y, writes out)", ns("BM_StreamOnly/1/real_time"),
             ns("BM_StreamOnly/2/real_time")),
            ("paper's per-sample loop", ns("BM_PaperLoop/real_time"), "-"),
            ("streaming compensator (`CompensateLog`)", ns("BM_Streaming/real_time"), "-")]
    for k, what in kernels.items():
        rows.append((f"blocked, {what}", ns(f"BM_Blocked/threads:1/kernels:{k}/real_time"),
                     ns(f"BM_Blocked/threads:2/kernels:{k}/real_time")))
    for c in (1, 4, 8, 16):
        rows.append((f"{c} channel{'s' if c > 1 else ''}",
                     ns(f"BM_Channels/channels:{c}/threads:1/real_time"),
                     ns(f"BM_Channels/channels:{c}/threads:2/real_time")))
    lines = [f"Measured on {machine(context)}, ns per sample (a `-` the processor lacks):", "",
             "| path | 1 thread | 2 threads |", "|---|---|---|"]
    lines += [f"| {a} | {b1} | {b2} |" for a, b1, b2 in rows]
    r = {t: b[f"BM_RatioToStream/threads:{t}/manual_time"] for t in (1, 2)}
    lines += ["", f"BM_RatioToStream, back to back: the blocked path takes "
              f"{r[1]['blocked_over_stream']:.2f}x the time of the plain stream on 1 thread and "
              f"{r[2]['blocked_over_stream']:.2f}x on 2 threads; the paper's loop takes "
              f"{r[1]['paper_over_blocked']:.2f}x and {r[2]['paper_over_blocked']:.2f}x as "
              f"long as the blocked path."]
    return "\n".join(lines)


def sweep_speed(build):
    context, b = bench(build, "sweep_bench")
    lines = [f"Measured on {machine(context)}:", "", "| ranks x threads | points/s | vs 1 x 1 |",
             "|---|---|---|"]
    for ranks, threads in ((1, 1), (1, 2), (2, 1), (2, 2)):
        name = f"BM_Sweep/ranks:{ranks}/threads:{threads}/iterations:2/manual_time"
        if name not in b:
            lines.append(f"| {ranks} x {threads} | - | - |")
            continue
        r = b[name]
        lines.append(f"| {ranks} x {threads} | {r['points_per_s']:.2f} | "
                     f"{r.get('speedup_vs_1x1', 1.0):.2f} |")
    one = b.get("BM_Sweep/ranks:1/threads:1/iterations:2/manual_time")
    if one:
        lines += ["", f"One worker takes {1 / one['points_per_s']:.2f} s a point, spawn and "
                  f"gather included."]
    return "\n".join(lines)


def main(build, src, only):
    parts = {"batch": ("docs/firmware.md", "batch-speed", batch_speed),
             "sweep": ("docs/sweeps.md", "sweep-speed", sweep_speed)}
    for key, (page, name, measure) in parts.items():
        if only and key != only:
            continue
        path = os.path.join(src, page)
        text = doc_parts.replace(open(path).read(), name, measure(build), page)
        open(path, "w").write(text)
        print(f"{page}: part {name} rewritten")
    return 0


if __name__ == "__main__":
    args = sys.argv[1:]
    only = None
    if "--only" in args:
        i = args.index("--only")
        only = args[i + 1]
        del args[i:i + 2]
    if len(args) != 2 or only not in (None, "batch", "sweep"):
        sys.exit(__doc__)
    sys.exit(main(os.path.abspath(args[0]), args[1], only))
