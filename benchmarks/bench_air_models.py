"""The glider in air: the fluid models the band split chooses between, measured in one run.

Each variant runs in a process of its own (its peak memory is its own) and prints one line:
unknowns (fluid), the frequency the longest-edge rule resolves air to, set-up time, direct
solve time per frequency and configuration, peak memory, and the wing acceleration and
wet-surface power of the unisolated and two-stage glider (drive x) at the frequencies
asked for. Variants:

* ``sphere``: the studies' low band, the enclosing sphere meshed like water
  (``studies._glider.medium_sizing``);
* ``box-L<thickness>-h<edge>``: a box of fluid with a Cartesian PML
  (:mod:`vibroacoustic.models.band_split`, 0.05 m clearance), e.g. ``box-L0.15-h0.04``, the
  studies' high band; ``--absorption 8`` checks the layer's convergence on the same mesh;
* ``one-way``: the sphere with ``coupling="one_way"``, against ``sphere`` (the studies keep
  the two-way system; ``docs/pml.md``).

Usage::

    python3 benchmarks/bench_air_models.py --mesh coarse --freq 280 450 1000 \\
        --variants sphere box-L0.15-h0.04
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def run_variant(variant: str, mesh: str, freqs: list[float], absorption: float) -> dict:
    """One variant in this process; returns what it measured."""
    import numpy as np

    from studies._glider import medium_sizing
    from vibroacoustic.materials import AIR
    from vibroacoustic.models.band_split import box_domain, box_sizing
    from vibroacoustic.models.glider import GliderSweep

    common = dict(configuration_names=["none", "two_stage"], medium="air", drives=("x",),
                  pml_absorption=absorption)
    if variant.startswith("box"):
        _, thickness, edge = variant.split("-")
        options = dict(sizing=box_sizing(mesh, AIR, float(edge[1:])),
                       fluid_domain=box_domain(AIR, pml_thickness=float(thickness[1:])),
                       power_method="wet_surface")
    elif variant in ("sphere", "one-way"):
        options = dict(sizing=medium_sizing("air", mesh),
                       coupling="one_way" if variant == "one-way" else "two_way")
    else:
        raise ValueError(f"variant={variant!r} is not allowed: sphere, one-way or "
                         "box-L<m>-h<m>")
    start = time.perf_counter()
    sweep = GliderSweep(**common, **options)
    setup = time.perf_counter() - start
    start = time.perf_counter()
    result = sweep.run(freqs, progress=False, method="direct")
    solve = (time.perf_counter() - start) / (2 * len(freqs))
    assert sweep.acoustic is not None
    return {"variant": variant, "absorption": absorption, "unknowns": sweep.n_unknowns,
            "fluid": int(sweep.acoustic.dofs.size),
            "resolved_hz": sweep.resolved_frequency_hz, "setup_s": setup,
            "solve_s": solve,
            "peak_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 20,
            "freq_hz": freqs,
            **{f"{q}_{c}": np.round(getattr(result, f"{q}_level_db")(c), 3).tolist()
               for q in ("acceleration", "sound_power") for c in ("none", "two_stage")}}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", default="coarse")
    parser.add_argument("--freq", nargs="+", type=float, default=[280.0, 450.0, 1000.0])
    parser.add_argument("--variants", nargs="+", default=["sphere", "box-L0.15-h0.04"])
    parser.add_argument("--absorption", type=float, default=4.0)
    parser.add_argument("--one", help=argparse.SUPPRESS)  # a child process's variant
    args = parser.parse_args(argv)
    if args.one:
        print(json.dumps(run_variant(args.one, args.mesh, args.freq, args.absorption)))
        return
    for variant in args.variants:
        child = subprocess.run(
            [sys.executable, __file__, "--one", variant, "--mesh", args.mesh,
             "--absorption", str(args.absorption), "--freq", *map(str, args.freq)],
            capture_output=True, text=True, check=True)
        r = json.loads(child.stdout.strip().splitlines()[-1])
        print(f"{r['variant']:18s} absorption {r['absorption']:g} Np: {r['unknowns']:,} "
              f"unknowns ({r['fluid']:,} fluid), air resolved to {r['resolved_hz']:.0f} Hz, "
              f"set-up {r['setup_s']:.0f} s, {r['solve_s']:.1f} s a frequency and "
              f"configuration, peak {r['peak_gib']:.1f} GiB", flush=True)
        for key in ("acceleration_none", "acceleration_two_stage", "sound_power_none",
                    "sound_power_two_stage"):
            print(f"    {key:24s} at {r['freq_hz']} Hz: {r[key]} dB", flush=True)


if __name__ == "__main__":
    main()
