#!/usr/bin/env python3
"""Compare the planner's LoG + Shi-Tomasi (coordinator example bench_corners)
with OpenCV's GaussianBlur + Laplacian(ksize=1) + goodFeaturesToTrack on the
same image and parameters. Run by scripts/bench-vs-opencv.sh.

Single runs are interleaved (ours, OpenCV with a float blur, OpenCV with an
8-bit blur, in rotating order) so that a busy machine hurts all alike: our
side is a resident `bench_corners --interleave` process that times one run
per line it reads. Each side reports the median of RUNS x ROUNDS runs after
a warm-up.
The last line is:
  bench-vs-opencv: ours X ms, opencv Y ms, ratio X/Y, corners matched M/K
where M counts OpenCV's corners that have one of ours within 1 px.
"""
import argparse
import json
import statistics
import subprocess
import sys
import time

import cv2
import numpy as np


def opencv_pipeline(img, ksize, sigma, max_corners, quality, min_distance, block_size, float_blur):
    if float_blur:
        src = img.astype(np.float32)
    else:
        src = img
    blur = cv2.GaussianBlur(src, (ksize, ksize), sigma, sigmaY=sigma, borderType=cv2.BORDER_REFLECT_101)
    log = cv2.Laplacian(blur, cv2.CV_32F, ksize=1, borderType=cv2.BORDER_REFLECT_101)
    corners = cv2.goodFeaturesToTrack(log, max_corners, quality, min_distance, blockSize=block_size)
    return corners


def time_once(fn):
    t0 = time.perf_counter()
    out = fn()
    return (time.perf_counter() - t0) * 1e3, out


def ours_command(args):
    return [args.ours_bin, args.image, "--sigma", str(args.sigma), "--quality", str(args.quality),
            "--min-distance", str(args.min_distance), "--block-size", str(args.block_size),
            "--max-corners", str(args.max_corners), "--warmup", str(args.warmup), "--interleave"]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--image", required=True)
    p.add_argument("--ours-bin", required=True)
    p.add_argument("--sigma", type=float, default=2.0)
    p.add_argument("--quality", type=float, default=0.01)
    p.add_argument("--min-distance", type=float, default=10.0)
    p.add_argument("--block-size", type=int, default=3)
    p.add_argument("--max-corners", type=int, default=4000)
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--warmup", type=int, default=5)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()

    img = cv2.imread(args.image, cv2.IMREAD_GRAYSCALE)
    if img is None:
        sys.exit(f"bench-vs-opencv: cannot read {args.image}")
    ksize = 2 * max(1, int(np.ceil(3.0 * args.sigma))) + 1
    print(f"image {args.image} {img.shape[1]}x{img.shape[0]}, sigma {args.sigma}, ksize {ksize}, "
          f"quality {args.quality}, minDistance {args.min_distance}, blockSize {args.block_size}, "
          f"maxCorners {args.max_corners}, {args.runs} runs x {args.rounds} rounds, "
          f"OpenCV {cv2.__version__}, {cv2.getNumThreads()} OpenCV threads")

    cv32 = lambda: opencv_pipeline(img, ksize, args.sigma, args.max_corners, args.quality,
                                   args.min_distance, args.block_size, True)
    cv8 = lambda: opencv_pipeline(img, ksize, args.sigma, args.max_corners, args.quality,
                                  args.min_distance, args.block_size, False)
    for _ in range(args.warmup):
        cv32()
        cv8()
    proc = subprocess.Popen(ours_command(args), stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True, bufsize=1)

    def ours_once():
        proc.stdin.write("run\n")
        proc.stdin.flush()
        return float(proc.stdout.readline()), None

    sides = {"ours": ours_once, "cv32": lambda: time_once(cv32), "cv8": lambda: time_once(cv8)}
    times = {k: [] for k in sides}
    cv_corners = None
    order = list(sides)
    for i in range(args.runs * args.rounds):
        for k in order[i % 3:] + order[:i % 3]:
            t, out = sides[k]()
            times[k].append(t)
            if k == "cv32":
                cv_corners = out
        if (i + 1) % args.runs == 0:
            done = slice(i + 1 - args.runs, i + 1)
            print(f"runs {i + 2 - args.runs}-{i + 1}: medians ours "
                  f"{statistics.median(times['ours'][done]):.2f} ms, "
                  f"opencv f32 {statistics.median(times['cv32'][done]):.2f} ms, "
                  f"opencv u8-blur {statistics.median(times['cv8'][done]):.2f} ms")
    out, _ = proc.communicate()
    if proc.returncode != 0:
        sys.exit(f"bench-vs-opencv: {args.ours_bin} failed (exit {proc.returncode})")
    ours = json.loads(out.strip().splitlines()[-1])
    x = statistics.median(times["ours"])
    y = statistics.median(times["cv32"])
    y8 = statistics.median(times["cv8"])
    print(f"minima: ours {min(times['ours']):.2f} ms, opencv f32 {min(times['cv32']):.2f} ms, "
          f"opencv u8-blur {min(times['cv8']):.2f} ms")
    theirs = np.zeros((0, 2)) if cv_corners is None else cv_corners.reshape(-1, 2)
    mine = np.array([[c[0], c[1]] for c in ours["corners"]]).reshape(-1, 2)
    matched = 0
    exact = 0
    for q in theirs:
        if len(mine):
            d = np.sqrt(((mine - q) ** 2).sum(axis=1))
            matched += int(d.min() <= 1.0)
            exact += int(d.min() == 0.0)
    same_order = sum(1 for a, b in zip(mine, theirs) if a[0] == b[0] and a[1] == b[1])
    print(f"ours {len(mine)} corners, OpenCV {len(theirs)}; {exact} at identical pixels; "
          f"{same_order} identical in rank order; against OpenCV with an 8-bit blur "
          f"(a coarser computation): {y8:.2f} ms, ratio {x / y8:.3f}")
    print(f"bench-vs-opencv: ours {x:.2f} ms, opencv {y:.2f} ms, ratio {x / y:.3f}, "
          f"corners matched {matched}/{len(theirs)}")


if __name__ == "__main__":
    main()
