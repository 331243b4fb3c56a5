"""Resident memory of one band of the glider's air sweep, measured in one run.

Builds the band's :class:`~vibroacoustic.models.glider.GliderSweep` (the studies' options,
``studies._glider.split_bands``), then prints the resident set after the set-up, its
peak during the set-up, and the resident set once the reduced sweep's symmetrically scaled
copy of one configuration's operator (``scaled_system``) exists beside it: the memory a
band starts its first factorisation from. With ``--sweep`` it then sweeps the band's
frequencies of the studies' grid (all three configurations, or only those of
``--configurations``, which are then the only ones built; checkpoints in
``--checkpoint-dir``) and reports the sweep's time, its expansion points and the peak,
the resident set being sampled every 10 s.

Usage::

    python3 benchmarks/bench_band_memory.py --mesh coarse --band top
    python3 benchmarks/bench_band_memory.py --mesh reference --band top --sweep \\
        --from-hz 1324.5 --checkpoint-dir runs/top --json top.json
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

BANDS = ("low", "high", "top")


def resident_gb() -> float:
    """The process's resident set now, GB (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * 4096 / 1e9


class Sampler:
    """The resident set every ``period_s`` seconds, in a daemon thread."""

    def __init__(self, period_s: float = 10.0) -> None:
        self.samples: list[tuple[float, float]] = []
        self._period = period_s
        threading.Thread(target=self._run, daemon=True).start()

    def _run(self) -> None:
        while True:
            self.samples.append((time.time(), resident_gb()))
            time.sleep(self._period)

    def peak_since(self, start: float) -> float:
        return max([gb for t, gb in self.samples if t >= start] + [resident_gb()])


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--mesh", default="coarse")
    parser.add_argument("--band", choices=BANDS, default="top")
    parser.add_argument("--medium", default="air")
    parser.add_argument("--sweep", action="store_true", help="sweep the band's frequencies")
    parser.add_argument("--from-hz", type=float, default=0.0,
                        help="with --sweep: the band's frequencies from here (default all)")
    parser.add_argument("--configurations", nargs="+", default=None,
                        help="build and sweep only these (default all three)")
    parser.add_argument("--checkpoint-dir", default=None)
    parser.add_argument("--json", default=None, help="write the report here")
    args = parser.parse_args(argv)

    import numpy as np

    from studies._glider import FREQ_HZ, split_bands
    from vibroacoustic.models.glider import GliderSweep
    from vibroacoustic.results import atomic_write
    from vibroacoustic.solve.reduced.sweep import scaled_system

    sampler = Sampler()
    start = time.time()
    options = split_bands(args.medium, args.mesh)[BANDS.index(args.band)]
    if args.configurations:
        options["configuration_names"] = tuple(args.configurations)
    sweep = GliderSweep(**options)
    report: dict = {"mesh": args.mesh, "band": args.band, "medium": args.medium,
                    "configurations": list(sweep.configurations),
                    "unknowns": int(sweep.active.size), "setup_s": round(sweep.setup_time_s, 1),
                    "resolved_frequency_hz": sweep.resolved_frequency_hz,
                    "setup_peak_gb": round(sampler.peak_since(start), 2),
                    "after_setup_gb": round(resident_gb(), 2)}
    operator = sweep.operators[sweep.configurations[-1]]
    load = np.asarray(sweep.load[sweep.active], dtype=complex)
    scaled = scaled_system(operator, load, 2 * np.pi * 1000.0)
    report["with_scaled_copy_gb"] = round(resident_gb(), 2)
    del scaled
    print(json.dumps(report), flush=True)
    if args.sweep:
        freq = np.asarray(FREQ_HZ, dtype=float)
        freq = freq[freq >= args.from_hz]
        limit = sweep.resolved_frequency_hz
        freq = freq if limit is None else freq[freq <= limit]
        began = time.time()
        result = sweep.run(freq, checkpoint_dir=args.checkpoint_dir)
        reduced = result.metadata.get("reduced", {})
        report.update({
            "frequencies": int(freq.size), "sweep_s": round(time.time() - began, 1),
            "sweep_peak_gb": round(sampler.peak_since(began), 2),
            "power_positive": bool(all(np.all(np.asarray(result.power[c]) > 0)
                                       for c in result.power)),
            "expansion_points": {c: len(r.get("expansion_hz", []))
                                 for c, r in reduced.items()},
            "factor_time_s": {c: r.get("factor_time_s") for c, r in reduced.items()},
            "solver": result.metadata.get("solver")})
        print(json.dumps(report, default=str), flush=True)
    if args.json:
        with atomic_write(args.json) as handle:
            handle.write(json.dumps(report, indent=1, default=str))
    return report


if __name__ == "__main__":
    main()
