#!/usr/bin/env python3
"""Markdown table of the criterion results of `cargo bench -p verify-bench --bench steps`.

Reads <criterion>/<group>/<bench>/new/{benchmark,estimates}.json and prints, per
benchmark: the median of the per-sample means with its 95 % confidence interval, the median
absolute deviation, and the mean. <criterion> is where criterion writes: $CRITERION_HOME, else
the workspace's target directory (as `cargo metadata` gives it, so CARGO_TARGET_DIR and a cargo
config are honoured) followed by /criterion.
"""
import json
import os
import pathlib
import subprocess
import sys


def criterion_dir() -> pathlib.Path:
    if os.environ.get("CRITERION_HOME"):
        return pathlib.Path(os.environ["CRITERION_HOME"])
    workspace = pathlib.Path(__file__).resolve().parents[2]
    metadata = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--no-deps"],
        cwd=workspace, check=True, capture_output=True, text=True,
    ).stdout
    return pathlib.Path(json.loads(metadata)["target_directory"]) / "criterion"


root = criterion_dir()
groups = sys.argv[1:] or ["step", "qp_solve"]


def fmt(ns: float) -> str:
    if ns < 1e3:
        return f"{ns:.1f} ns"
    if ns < 1e6:
        return f"{ns / 1e3:.3f} µs"
    return f"{ns / 1e6:.3f} ms"


print("| benchmark | median | 95 % CI of the median | MAD | mean |")
print("| --- | --- | --- | --- | --- |")
for group in groups:
    for new in sorted((root / group).glob("*/new")):
        bench = json.loads((new / "benchmark.json").read_text())
        est = json.loads((new / "estimates.json").read_text())
        med = est["median"]
        ci = med["confidence_interval"]
        print(
            f"| {bench['full_id']} | {fmt(med['point_estimate'])} "
            f"| {fmt(ci['lower_bound'])} – {fmt(ci['upper_bound'])} "
            f"| {fmt(est['median_abs_dev']['point_estimate'])} "
            f"| {fmt(est['mean']['point_estimate'])} |"
        )
