#!/usr/bin/env python3
"""Time meshio 5.3.5 reading an ABAQUS deck against kdfem's parser on the same file.

Usage:
    python3 bench/meshio_compare.py [DECK.inp] [--repeat N]

Without DECK, the 1,000,000-node / 1,000,000-C3D8 deck of `benches/inp_throughput.rs` is
generated (via `cargo bench --bench inp_throughput` with KDFEM_BENCH_KEEP). kdfem is timed with
`examples/parse_deck.rs` (release build), which prints the parse time of `inp::parse_file`.
Best of N runs each (default 3 for kdfem, 1 for meshio, which is slow on a 100 MB deck).
Fair-benchmark rules (reference/inp-parsers-and-meshio.md): one *NODE block, upper-case types.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def kdfem_parse_seconds(deck: Path, repeat: int) -> float:
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--example", "parse_deck"], cwd=ROOT, check=True
    )
    exe = ROOT / "target" / "release" / "examples" / "parse_deck"
    best = float("inf")
    for _ in range(repeat):
        out = subprocess.run([str(exe), str(deck)], capture_output=True, text=True, check=True).stdout
        for line in out.splitlines():
            if line.startswith("parse_seconds"):
                best = min(best, float(line.split()[1]))
    return best


def meshio_read_seconds(deck: Path, repeat: int):
    import meshio  # noqa: PLC0415 (imported late so --help works without it)

    best = float("inf")
    mesh = None
    for _ in range(repeat):
        t = time.perf_counter()
        mesh = meshio.read(str(deck), file_format="abaqus")
        best = min(best, time.perf_counter() - t)
    return best, mesh, meshio.__version__


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("deck", nargs="?", type=Path)
    ap.add_argument("--repeat", type=int, default=3, help="kdfem runs (best of)")
    ap.add_argument("--meshio-repeat", type=int, default=1, help="meshio runs (best of)")
    args = ap.parse_args()

    tmp = None
    deck = args.deck
    if deck is None:
        tmp = tempfile.TemporaryDirectory()
        deck = Path(tmp.name) / "bench_1m.inp"
        env = dict(os.environ, KDFEM_BENCH_KEEP=str(deck))
        subprocess.run(["cargo", "bench", "--bench", "inp_throughput"], cwd=ROOT, env=env, check=True)
    size_mb = deck.stat().st_size / 1e6

    ours = kdfem_parse_seconds(deck, args.repeat)
    theirs, mesh, version = meshio_read_seconds(deck, args.meshio_repeat)
    cells = sum(len(c.data) for c in mesh.cells)
    print(f"deck               {deck} ({size_mb:.1f} MB)")
    print(f"kdfem parse        {ours:.3f} s  ({size_mb / ours:.1f} MB/s)")
    print(f"meshio {version} read {theirs:.3f} s  ({size_mb / theirs:.1f} MB/s; {len(mesh.points)} points, {cells} cells)")
    print(f"ratio              meshio / kdfem = {theirs / ours:.1f}x")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
