"""Store benchmark: append a 100 000-measurement session in batches, then read it back.

Run from backend/: ``uv run python ../bench/bench_store.py [--measurements N] [--batch N]``.
Prints the write rate (one transaction, synchronous=FULL, per batch), the time to read
the whole log back as Measurement objects (what a restarted station starts from; best and
median of a few reads, each through a freshly opened store) and the file size.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from earshot.dsp.geometry import PairGeometry
from earshot.fusion.measurement import Measurement
from earshot.store import Store

MICS_M = ((0.0, 0.10), (0.0, -0.10))


def measurements(count: int, seed: int = 0) -> list[Measurement]:
    """`count` readings of a 20 cm pair at 48 kHz (57 lags of evidence), one peak each."""
    rng = np.random.default_rng(seed)
    pair = PairGeometry.from_mics(MICS_M, 48000.0, 343.0)
    evidence = rng.standard_normal((count, pair.lag_count)).astype(np.float32)
    return [
        Measurement(
            robot="r1",
            t_s=0.25 * i,
            pair=pair,
            energy_dbfs=-30.0,
            evidence=evidence[i],
            noise_deviation=0.05,
            peak_lags_samples=(float(rng.uniform(-28, 28)),),
            peak_scores=(0.8,),
        )
        for i in range(count)
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--measurements", type=int, default=100_000)
    parser.add_argument("--batch", type=int, default=50, help="measurements per robot batch")
    parser.add_argument("--repeat", type=int, default=5, help="read the log back this often")
    args = parser.parse_args()
    log = measurements(args.measurements)
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "bench.db"
        with Store.open(path) as store:
            session = store.create_session("bench").id
            store.register_robot(session, "r1", MICS_M)
            start = time.perf_counter()
            for seq, first in enumerate(range(0, len(log), args.batch)):
                store.append_measurements(session, "r1", seq, log[first : first + args.batch])
            write_s = time.perf_counter() - start
        del log[1:]  # a re-fuse reads the log into a process that does not hold it already
        size_mb = sum(p.stat().st_size for p in Path(directory).iterdir()) / 1e6
        read_s = []
        for _ in range(args.repeat):
            with Store.open(path) as store:
                start = time.perf_counter()
                read = store.measurements(session)
                read_s.append(time.perf_counter() - start)
    count = len(read)
    batches = -(-count // args.batch)
    print(f"{count} measurements, {read[0].pair.lag_count} lags each, batches of {args.batch}")
    print(
        f"write: {write_s:.2f} s ({count / write_s:,.0f} measurements/s, "
        f"{1e3 * write_s / batches:.2f} ms a batch transaction)"
    )
    best_s, median_s = min(read_s), statistics.median(read_s)
    print(
        f"read back: best {best_s:.3f} s, median {median_s:.3f} s of {len(read_s)} "
        f"({1e6 * best_s / count:.1f} µs a measurement)"
    )
    print(f"file: {size_mb:.1f} MB ({1e6 * size_mb / count:.0f} bytes a measurement)")


if __name__ == "__main__":
    main()
