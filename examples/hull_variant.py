"""A hull variant through the glider study, against the built-in glider.

Builds a hull of its own with trimesh (a body of revolution, radius 0.1 m against the
built-in 0.11 m, length 1.4 m, an ellipsoidal nose and a tapering tail instead of flat
caps), writes it as STL, places the glider's section in it
(:class:`geometry.HullGlider`), sweeps the three isolation configurations in vacuo and in
water, sweeps the built-in glider on the same mesh preset and frequencies, and plots the
wing acceleration and the insertion loss of both (1/3-octave bands, drive ``x``).

Usage::

    python examples/hull_variant.py [OUT_DIR]         # default: results/hull_variant

Writes ``OUT_DIR/hull.stl``, ``OUT_DIR/hull_variant.png``, ``OUT_DIR/built-in_glider.nc``
and ``OUT_DIR/hull_variant.nc`` (each glider's dataset,
:func:`vibroacoustic.models.glider_result.glider_dataset`) and ``OUT_DIR/metadata.json``
(the sweeps'). On ``coarse`` at 200 frequencies from 10 to 2000 Hz it took 17 minutes on
two cores, 7.6 GB at the peak (docs/hull_variants.md). The same
sweep without code: ``vibroacoustic study fig15 fig16 fig17 --hull OUT_DIR/hull.stl``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from geometry import HullGlider, revolved_hull
from studies._glider import GliderModel, run_media
from vibroacoustic.models.glider_result import glider_dataset

#: The example's hull, m.
RADIUS, LENGTH, NOSE, TAIL = 0.1, 1.4, 0.25, 0.35
#: Mesh preset and frequencies, Hz.
MESH = "coarse"
FREQ_HZ = np.geomspace(10.0, 2000.0, 200)
MEDIA = ("vacuum", "water")


def make_hull(path: Path) -> Path:
    """Write the hull's closed surface (STL, metres): an ellipsoidal nose of length
    ``NOSE``, a cylinder of ``RADIUS`` and a tail closing as ``1 - s^2`` over ``TAIL``
    (:func:`geometry.revolved_hull`; any closed trimesh surface would do)."""
    revolved_hull(RADIUS, LENGTH, NOSE, TAIL).export(path)
    return path


def plot(datasets: dict, path: Path) -> Path:
    """Band wing acceleration (vacuum, water) and band insertion loss of both gliders."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 8), sharex=True)
    styles = {"built-in glider": "-", "hull variant": "--"}
    for name, ds in datasets.items():
        d = ds.sel(drive="x")
        bands = d["band_hz"].values
        for col, medium in enumerate(MEDIA):
            m = d.sel(medium=medium)
            for c in m["configuration"].values:
                axes[0, col].semilogx(bands, m["band_wing_accel_level_db"].sel(
                    configuration=c), styles[name], label=f"{name}, {c}")
                if c != "none":
                    axes[1, col].semilogx(bands, m["band_insertion_loss_db"].sel(
                        configuration=c), styles[name], label=f"{name}, {c}")
    for col, medium in enumerate(MEDIA):
        # grey where either glider's mesh stops resolving its waves
        limit = min(float(ds["valid_up_to_hz"].sel(medium=medium)) for ds in datasets.values())
        for row in range(2):
            axes[row, col].axvspan(limit, 2500.0, color="0.9", zorder=0)
        axes[0, col].set_title(f"{medium}: wing, 1 N along x (grey: above {limit:.0f} Hz)")
        axes[1, col].set_title(f"{medium}: insertion loss (negative: the rings isolate)")
    for ax in axes[0]:
        ax.set_ylabel("band level, dB re 1e-6 m/s^2")
    for ax in axes[1]:
        ax.set_ylabel("band insertion loss, dB")
        ax.set_xlabel("1/3-octave band, Hz")
    for ax in axes.flat:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"hull variant (R {RADIUS} m, L {LENGTH} m, ellipsoidal nose) against the "
                 f"built-in glider; {MESH} mesh, damped, neutrally buoyant modules")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    return path


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    hull = HullGlider(str(make_hull(out / "hull.stl")))
    print(f"section fitted: hull radius {hull.section.hull_radius:.4f} m (bore "
          f"{hull.section.hull_inner_radius:.4f} m), hull volume {hull.hull_volume:.5f} m^3")
    datasets = {}
    metadata = {}
    for name, model in (("built-in glider", GliderModel()),
                        ("hull variant", GliderModel(glider=hull))):
        results = run_media(MEDIA, MESH, FREQ_HZ, model=model,
                            sweep_options={"checkpoint_dir": out / "checkpoints"})
        datasets[name] = glider_dataset(results)
        metadata[name] = {m: r.metadata for m, r in results.items()}
    for name, ds in datasets.items():
        ds.expand_dims(glider=[name]).to_netcdf(out / f"{name.replace(' ', '_')}.nc",
                                                engine="h5netcdf", invalid_netcdf=True)
    (out / "metadata.json").write_text(json.dumps(metadata, indent=2, default=str))
    print(plot(datasets, out / "hull_variant.png"))


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results") / "hull_variant")
