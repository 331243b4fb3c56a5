"""Command line: ``vibroacoustic study --list``, ``vibroacoustic study NAME [--out DIR]`` and
``vibroacoustic solve CASE.toml [--out DIR]``."""

from __future__ import annotations

import argparse
import contextlib
import errno
import inspect
import logging
import os
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from geometry._validate import LENGTH_UNITS as HULL_UNITS
from geometry.sizing import PRESETS

from . import __version__
from .materials import MEDIA

__all__ = ["main", "build_parser"]

logger = logging.getLogger("vibroacoustic")

#: Name of the log file each command appends to in its output folder.
LOG_FILE = "vibroacoustic.log"

_PACKAGE_LOGGERS = ("vibroacoustic", "studies", "geometry")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``vibroacoustic`` command."""
    parser = argparse.ArgumentParser(
        prog="vibroacoustic",
        description="Vibration and underwater noise of autonomous underwater gliders "
        "with single- and two-stage rubber-ring isolators (after Liu et al. 2022).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    verbosity = parser.add_mutually_exclusive_group()
    verbosity.add_argument("-v", "--verbose", action="store_true",
                           help="show progress messages on the terminal too (the log file "
                           "then also gets debug messages)")
    verbosity.add_argument("-q", "--quiet", action="store_true",
                           help="no progress bars: warnings and errors only")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (by default one line)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    study = sub.add_parser("study", help="run a study (figures of the paper and beyond)",
                           description="Run studies; each writes DIR/<study>/ with one CSV "
                           "and one PNG per figure panel and a metadata.json.")
    study.add_argument("names", nargs="*", metavar="NAME",
                       help="study or group name(s); see --list")
    study.add_argument("--list", action="store_true", help="list the studies and exit")
    study.add_argument("--out", type=Path, default=Path("results"), metavar="DIR",
                       help="output folder (default: ./results)")
    study.add_argument("--no-plots", action="store_true", help="write CSV and metadata only")
    study.add_argument("--no-fields", action="store_true",
                       help="glider studies: write no VTU field snapshots (by default they "
                       "go to DIR/<study>/fields/)")
    study.add_argument("--mesh", choices=tuple(PRESETS), default=None,
                       help="mesh preset of finite-element studies (default: the study's; "
                       "'default' for the glider, resolved to 2 kHz)")
    study.add_argument("--paper", action="store_true",
                       help="glider studies: the paper's configuration (undamped rubber, "
                       "all-aluminium densities, axial drive only, mean |a| over the wing, "
                       "every 50 Hz); the options below change it")
    study.add_argument("--damping", default=None, metavar="MODEL",
                       help="rubber damping of glider and ring studies: 'viscoelastic' "
                       "(default: frequency-dependent modulus, docs/damping.md), 'none' "
                       "(the paper's undamped rubber) or a constant loss factor, e.g. 0.1")
    study.add_argument("--drives", default=None, metavar="D[,D...]",
                       help="glider studies: drive directions, solved together: x, y, z (1 N "
                       "on the power module) and rx (1 N m about the axis); default x,y,z")
    study.add_argument("--surface-average", choices=("rms", "mean_abs"), default=None,
                       help="glider studies: the wing response, the spatial RMS acceleration "
                       "(default) or the mean of |a| over the wing's front face")
    study.add_argument("--buoyancy", choices=("neutral", "paper"), default=None,
                       help="glider studies: neutrally buoyant modules (default) or the "
                       "paper's all-aluminium densities")
    study.add_argument("--hull", type=Path, default=None, metavar="FILE",
                       help="glider studies: place the glider's section in this hull "
                       "(STL, OBJ, PLY, STEP, IGES or BREP: the closed outer surface, axis "
                       "along x; docs/hull_variants.md) instead of the built-in hull")
    study.add_argument("--hull-units", choices=tuple(HULL_UNITS), default="m",
                       help="length unit of an STL, OBJ or PLY --hull (default m; CAD files "
                       "declare theirs)")
    study.add_argument("--hull-wings", type=Path, default=None, metavar="FILE",
                       help="with --hull: your own wings and fins (closed bodies, the hull's "
                       "format, unit and coordinates) instead of the section's plates")
    study.add_argument("--freq-min", type=float, default=None, metavar="HZ",
                       help="lowest frequency, Hz (with --freq-max and --freq-count)")
    study.add_argument("--freq-max", type=float, default=None, metavar="HZ",
                       help="highest frequency, Hz")
    study.add_argument("--freq-count", type=int, default=None, metavar="N",
                       help="number of equally spaced frequencies")
    study.add_argument("--checkpoint", type=Path, default=None, metavar="DIR",
                       help="glider studies: checkpoint folder of the reduced sweeps "
                       "(default: DIR/checkpoints of --out); a killed study run again "
                       "continues, and studies sharing a medium reuse its sweep")
    study.add_argument("--no-checkpoint", action="store_true",
                       help="glider studies: keep no checkpoints")
    _add_parallel_options(
        study, "glider studies: run the configurations",
        "; checkpoints and fields must be on a file system the workers share",
        "each holds its own factorisation: about 11 GB peak on the reference mesh in vacuo")

    mesh = sub.add_parser("mesh", help="build a glider or ring mesh and render it to PNG",
                          description="Build (or take from the cache) a mesh of the default "
                          "glider or of one of its rings, write the .msh and a PNG picture.")
    mesh.add_argument("part", choices=("glider", "ring1", "ring2"),
                      help="what to mesh: the glider section, or its O-ring / C-ring")
    mesh.add_argument("--preset", choices=tuple(PRESETS), default="coarse",
                      help="mesh preset (default: coarse)")
    mesh.add_argument("--medium", choices=tuple(MEDIA), default="vacuum",
                      help="glider only: add a fluid sphere and PML of this medium")
    mesh.add_argument("--hull", type=Path, default=None, metavar="FILE",
                      help="glider only: place the section in this hull (as for 'study')")
    mesh.add_argument("--hull-units", choices=tuple(HULL_UNITS), default="m",
                      help="length unit of an STL, OBJ or PLY --hull (default m)")
    mesh.add_argument("--hull-wings", type=Path, default=None, metavar="FILE",
                      help="with --hull: your own wings and fins (as for 'study')")
    mesh.add_argument("--out", type=Path, default=Path("results") / "mesh", metavar="DIR",
                      help="output folder (default: ./results/mesh)")

    solve = sub.add_parser("solve", help="solve a case file (your own gmsh mesh, no code)",
                           description="Solve a TOML case file (schema: docs/case_files.md) "
                           "and write DIR/results.csv (freq_hz, then the outputs) and "
                           "DIR/metadata.json.")
    solve.add_argument("case", type=Path, metavar="CASE.toml", help="the case file")
    solve.add_argument("--out", type=Path, default=None, metavar="DIR",
                       help="output folder (default: ./results/<case name>)")
    _add_parallel_options(solve, "solve chunks of frequencies", "",
                          "each assembles nothing: the operator travels to it once")
    design = sub.add_parser(
        "design", help="explore ring designs: insertion loss, sag and resonance per design",
        description="Sweep a grid of ring hardnesses (and loss factors) through one reduced "
        "model per isolation configuration; write DIR/designs.csv, DIR/designs.nc, heat maps "
        "of the band insertion loss and DIR/metadata.json (the best designs meeting the "
        "limits). docs/isolator_designs.md.")
    design.add_argument("--hs1", type=float, nargs="+", default=[40, 50, 60, 70, 80, 90],
                        metavar="H", help="ring 1 Shore A hardnesses (default 40 .. 90 by 10)")
    design.add_argument("--hs2", type=float, nargs="+", default=None, metavar="H",
                        help="ring 2 Shore A hardnesses (default those of ring 1)")
    design.add_argument("--loss", type=float, nargs="+", default=[0.0], metavar="ETA",
                        help="loss factors added to both rings' rubber (default 0)")
    design.add_argument("--medium", choices=tuple(MEDIA), default="water",
                        help="surrounding medium (default water)")
    design.add_argument("--mesh", choices=tuple(PRESETS), default="coarse",
                        help="mesh preset (default coarse)")
    design.add_argument("--drives", default="x,y,z", metavar="D[,D...]",
                        help="drive directions (default x,y,z)")
    design.add_argument("--configurations", nargs="+", default=["single_stage", "two_stage"],
                        choices=("single_stage", "two_stage"),
                        help="isolated configurations to design (default both)")
    design.add_argument("--freq-min", type=float, default=10.0, metavar="HZ")
    design.add_argument("--freq-max", type=float, default=2000.0, metavar="HZ")
    design.add_argument("--freq-count", type=int, default=1991, metavar="N")
    design.add_argument("--bands", type=int, default=1, metavar="N",
                        help="frequency bands of equal width with a reduced basis each "
                             "(default 1)")
    design.add_argument("--separate-drives", action="store_true",
                        help="a reduced basis per drive direction (shared factorisations)")
    design.add_argument("--max-sag-mm", type=float, default=None, metavar="MM",
                        help="flag designs whose power module or battery sags more (mm)")
    design.add_argument("--min-resonance-hz", type=float, default=None, metavar="HZ",
                        help="flag designs whose first isolator resonance is lower")
    design.add_argument("--max-resonance-hz", type=float, default=None, metavar="HZ",
                        help="flag designs whose first isolator resonance is higher")
    design.add_argument("--out", type=Path, default=Path("results") / "designs", metavar="DIR",
                        help="output folder (default ./results/designs)")
    design.add_argument("--no-plots", action="store_true", help="no heat maps")
    design.add_argument("--checkpoint", type=Path, default=None, metavar="DIR",
                        help="checkpoint folder (default DIR/checkpoints of --out)")
    _add_parallel_options(design, "run each (configuration, band) design sweep",
                          "; checkpoints on a file system the workers share",
                          "each holds its configuration's operator and factorisation")
    return parser


def _add_parallel_options(parser: argparse.ArgumentParser, what: str, cluster_note: str,
                          worker_note: str) -> None:
    """``--scheduler`` and ``--workers`` (checked by :func:`_check_parallel_options`): where
    ``what`` runs, with what a cluster and each local worker need."""
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help=f"{what} on the Dask cluster at ADDRESS (e.g. "
                        f"tcp://10.0.0.5:8786{cluster_note}), or 'serial': one after another "
                        "here with one BLAS thread, bit for bit what a cluster gives")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help=f"{what} on a local cluster of N processes ({worker_note})")


def _explore_designs(args: argparse.Namespace) -> int:
    from .design_output import explore_designs
    from .models.design_constraints import ConstraintLimits
    from .models.designs import design_grid, frequency_bands
    from .models.drives import check_drives

    freq_hz = _frequency_option(args)  # every option is checked before anything is written
    frequency_bands(args.bands, freq_hz)
    _check_parallel_options(args)
    designs = design_grid(args.hs1, args.hs2, args.loss)
    limits = ConstraintLimits(
        None if args.max_sag_mm is None else 1e-3 * args.max_sag_mm,
        args.min_resonance_hz, args.max_resonance_hz)
    drives = check_drives(tuple(d.strip() for d in args.drives.split(",") if d.strip()))
    with _log_file(args.out, args.verbose):
        explore_designs(
            designs, freq_hz, medium=args.medium, mesh=args.mesh, drives=drives,
            configurations=args.configurations, limits=limits, out=args.out, bands=args.bands,
            separate_drives=args.separate_drives,
            checkpoint_dir=args.checkpoint or args.out / "checkpoints",
            plots=not args.no_plots, scheduler=args.scheduler, n_workers=args.workers)
    print(args.out / "designs.csv")
    return 0


def _solve_case(args: argparse.Namespace) -> int:
    from .case import CaseError, load_case, solve_case
    from .case.checks import check_groups, mesh_groups

    try:
        _check_parallel_options(args)
        case = load_case(args.case, check_mesh=False)  # the schema: nothing written yet
        out = args.out if args.out is not None else Path("results") / case.name
        if case.mesh_build is None:  # the groups against the mesh, before the log too
            check_groups(case, mesh_groups(case.mesh_file))
        with _log_file(out, args.verbose):  # solve_case meshes a [mesh.build] case in here
            result = solve_case(case, out, scheduler=args.scheduler, n_workers=args.workers)
    except CaseError as err:
        print(f"vibroacoustic solve: {args.case}: {err}", file=sys.stderr)
        return 2
    for path in result.paths:
        print(path)
    return 0


class _AtLeast(logging.Filter):
    """Pass records of ``level`` and above (a filter, not a handler level, because tqdm's
    ``logging_redirect_tqdm`` copies a console handler's filters but not its level)."""

    def __init__(self, level: int) -> None:
        super().__init__()
        self.level = level

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= self.level


def _is_terminal(handler: logging.Handler) -> bool:
    return (isinstance(handler, logging.StreamHandler)
            and getattr(handler, "stream", None) in (sys.stdout, sys.stderr))


def _configure_logging(verbose: bool, quiet: bool) -> None:
    """Quiet terminal: warnings and errors (and progress bars) by default, progress messages
    too with ``-v``, no progress bars with ``-q``. Everything this package logs at INFO
    (DEBUG with ``-v``) also goes to the run's log file (:func:`_log_file`). Other
    packages log at WARNING; Python warnings are logged like the package's own."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s",
                        stream=sys.stderr)
    logging.captureWarnings(True)
    for name in _PACKAGE_LOGGERS:
        logging.getLogger(name).setLevel(logging.DEBUG if verbose else logging.INFO)
    for handler in logging.getLogger().handlers:
        if _is_terminal(handler):
            for old in [f for f in handler.filters if isinstance(f, _AtLeast)]:
                handler.removeFilter(old)
            handler.addFilter(_AtLeast(logging.INFO if verbose else logging.WARNING))


@contextlib.contextmanager
def _progress_bars(shown: bool) -> Iterator[None]:
    """Show or hide every progress bar of the run (tqdm reads ``TQDM_*`` variables as the
    defaults of each bar, in this process and in the worker processes it starts)."""
    before = os.environ.get("TQDM_DISABLE")
    if not shown:
        os.environ["TQDM_DISABLE"] = "1"
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("TQDM_DISABLE", None)
        else:
            os.environ["TQDM_DISABLE"] = before


@contextlib.contextmanager
def _log_file(folder: Path, verbose: bool) -> Iterator[None]:
    """Append this run's log to ``folder/vibroacoustic.log`` (:data:`LOG_FILE`): the command
    line, the package's messages at INFO (DEBUG with ``-v``), warnings, and the traceback
    of an error that ends the run (the terminal shows it only with ``--debug``)."""
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "Not a directory (--out names the output "
                                 "folder)", str(folder))
    folder.mkdir(parents=True, exist_ok=True)
    handler = logging.FileHandler(folder / LOG_FILE, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    handler.setLevel(logging.DEBUG if verbose else logging.INFO)
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        logger.info("vibroacoustic %s: %s", __version__, " ".join(sys.argv[1:]))
        try:
            yield
        except BaseException as err:
            record = logger.makeRecord(logger.name, logging.ERROR, __file__, 0,
                                       "run ended by %s: %s", (type(err).__name__, err),
                                       sys.exc_info())
            handler.handle(record)  # the file only
            raise
    finally:
        root.removeHandler(handler)
        handler.close()


def _frequency_option(args: argparse.Namespace):
    """``numpy.linspace(freq_min, freq_max, freq_count)`` from the --freq-* options, or None."""
    given = [args.freq_min, args.freq_max, args.freq_count]
    if all(v is None for v in given):
        return None
    if any(v is None for v in given):
        raise ValueError("--freq-min, --freq-max and --freq-count go together")
    import numpy as np

    from . import _validate as check

    low = check.positive("freq_min", args.freq_min)
    high = check.positive("freq_max", args.freq_max)
    if low >= high:
        raise ValueError(f"freq_min={low!r} is not allowed: must be below freq_max={high!r}")
    if args.freq_count < 1 or args.freq_count > check.MAX_FREQUENCIES:
        raise ValueError(f"freq_count={args.freq_count!r} is not allowed: must be in "
                         f"[1, {check.MAX_FREQUENCIES}]")
    return np.linspace(low, high, args.freq_count)


def _damping_option(text: str | None) -> str | float | None:
    """``--damping``: a damping model's name or a constant loss factor."""
    if text is None or text in ("viscoelastic", "none"):
        return text
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value >= 0 and value < float("inf")):
        raise ValueError(f"damping={text!r} is not allowed: must be 'viscoelastic', 'none' or "
                         "a loss factor >= 0")
    return value


def _model_option(args: argparse.Namespace, damping: str | float | None):
    """The glider studies' model from --paper, --damping, --drives, --surface-average and
    --buoyancy, or ``None`` (the study's default) if none is given."""
    changes: dict = {}
    if damping is not None:
        changes["damping"] = damping
    if args.drives is not None:
        changes["drives"] = tuple(d.strip() for d in args.drives.split(",") if d.strip())
    if args.surface_average is not None:
        changes["surface_average"] = args.surface_average
    if args.buoyancy is not None:
        changes["buoyancy"] = args.buoyancy
    if args.hull is not None:
        changes["glider"] = _hull_glider(args)
    if not changes:
        return None
    import dataclasses

    from studies._glider import DEFAULT_MODEL, PAPER_MODEL

    return dataclasses.replace(PAPER_MODEL if args.paper else DEFAULT_MODEL, **changes)


def _hull_glider(args: argparse.Namespace):
    """The :class:`geometry.HullGlider` of --hull, --hull-units and --hull-wings."""
    from geometry.hull_glider import HullGlider

    wings = None if args.hull_wings is None else str(args.hull_wings)
    return HullGlider(str(args.hull), units=args.hull_units, wings=wings)


def _sweep_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of ``GliderSweep.run`` from --checkpoint, --scheduler, --workers."""
    options: dict = {}
    if not args.no_checkpoint:
        options["checkpoint_dir"] = (args.checkpoint if args.checkpoint is not None
                                     else args.out / "checkpoints")
    if args.scheduler is not None:
        options["scheduler"] = args.scheduler
    if args.workers is not None:
        options["n_workers"] = args.workers
    return options


def _check_parallel_options(args: argparse.Namespace) -> None:
    if getattr(args, "no_checkpoint", False) and args.checkpoint is not None:
        raise ValueError("--checkpoint and --no-checkpoint are not allowed together")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"workers={args.workers!r} is not allowed: must be >= 1")
    if args.workers is not None and args.scheduler is not None:
        raise ValueError("--workers is not allowed with --scheduler: the cluster at "
                         f"{args.scheduler!r} has its own workers")
    from .parallel import check_scheduler

    check_scheduler(args.scheduler, args.workers)


def _run_studies(args: argparse.Namespace) -> int:
    import studies
    from tqdm import tqdm
    from tqdm.contrib.logging import logging_redirect_tqdm

    from .study_output import write_study

    if args.list:
        catalogue = studies.describe()
        width = max(map(len, catalogue))
        for name, text in catalogue.items():
            default = "  [default]" if name == studies.DEFAULT_STUDY else ""
            print(f"{name:<{width}}  {text}{default}")
        return 0
    if not args.names:
        print("vibroacoustic study: give a NAME or --list", file=sys.stderr)
        return 2
    try:
        names = [n for arg in args.names for n in studies.resolve(arg)]
    except ValueError as err:
        print(f"vibroacoustic study: {err}", file=sys.stderr)
        return 2
    try:
        freq_hz = _frequency_option(args)
        _check_parallel_options(args)
        damping = _damping_option(args.damping)
        if args.hull_wings is not None and args.hull is None:
            raise ValueError("--hull-wings is not allowed without --hull")
        model = _model_option(args, damping)
        glider_flags = any(value is not None for value in (
            args.drives, args.surface_average, args.buoyancy, args.hull))
    except (ValueError, OSError) as err:  # OSError: a --hull file that cannot be read
        print(f"vibroacoustic study: {err}", file=sys.stderr)
        return 2
    plans = []  # every study's options are checked before anything is written
    for name in names:
        module = studies.load(name)
        accepted = inspect.signature(module.run).parameters
        options: dict = {}
        glider = "model" in accepted  # the glider studies take damping in the model
        for key, value, flag in (
                ("mesh", args.mesh, "--mesh"), ("freq_hz", freq_hz, "--freq-*"),
                ("paper", args.paper or None, "--paper"),
                ("model", model if glider or glider_flags else None,
                 "--drives/--surface-average/--buoyancy/--hull"),
                ("damping", None if glider else damping, "--damping")):
            if value is None:
                continue
            if key not in accepted:
                print(f"vibroacoustic study: {name} takes no {flag}", file=sys.stderr)
                return 2
            options[key] = value
        if "fields_dir" in accepted and not args.no_fields:
            options["fields_dir"] = args.out / name / "fields"
        if "sweep_options" in accepted:
            options["sweep_options"] = _sweep_options(args)
        elif args.scheduler is not None or args.workers is not None:
            print(f"vibroacoustic study: {name} takes no --scheduler/--workers",
                  file=sys.stderr)
            return 2
        plans.append((name, module, options))
    with logging_redirect_tqdm(), _log_file(args.out, args.verbose):
        for name, module, options in tqdm(plans, desc="studies", unit="study",
                                          disable=len(plans) < 2):
            start = time.perf_counter()
            result = module.run(**options)
            result.metadata["wall_time_s"] = round(time.perf_counter() - start, 3)
            paths = write_study(result, args.out, plots=not args.no_plots)
            logger.info("%s: %d files in %s (%.2f s)", name, len(paths), args.out / name,
                        result.metadata["wall_time_s"])
    return 0


def _build_mesh(args: argparse.Namespace) -> int:
    with _log_file(args.out, args.verbose):
        return _write_mesh(args)


def _write_mesh(args: argparse.Namespace) -> int:
    import shutil

    from geometry import FluidDomain, GliderGeometry, cached_glider_mesh, cached_ring_mesh
    from geometry.render import render_mesh_png

    glider = GliderGeometry()
    if args.hull_wings is not None and args.hull is None:
        raise ValueError("--hull-wings is not allowed without --hull")
    if args.hull is not None and args.part != "glider":
        raise ValueError(f"--hull is not allowed with part={args.part!r}: only the glider has "
                         "a hull")
    if args.part == "glider":
        material = MEDIA[args.medium]
        fluid = None if material is None else FluidDomain(material=material)
        body = glider if args.hull is None else _hull_glider(args)
        path = cached_glider_mesh(body, fluid=fluid, sizing=args.preset)
        stem = (f"glider_{args.preset}_{args.medium}" if args.hull is None
                else f"{args.hull.stem}_{args.preset}_{args.medium}")
    else:
        ring = glider.ring1 if args.part == "ring1" else glider.ring2
        fraction = {"coarse": 1.0, "reference": 0.5, "fine": 1.0 / 3.0}[args.preset]
        path = cached_ring_mesh(ring, mesh_size=fraction * min(ring.thickness, ring.width))
        stem = f"{args.part}_{args.preset}"
    args.out.mkdir(parents=True, exist_ok=True)
    msh = shutil.copyfile(path, args.out / f"{stem}.msh")
    png = render_mesh_png(msh, args.out / f"{stem}.png")
    logger.info("wrote %s and %s", msh, png)
    print(png)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vibroacoustic`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(args.verbose, args.quiet)
    commands = {"study": _run_studies, "mesh": _build_mesh, "solve": _solve_case,
                "design": _explore_designs}
    if args.command not in commands:
        parser.print_help()
        return 0
    try:
        with _progress_bars(not args.quiet):
            return commands[args.command](args)
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"vibroacoustic {args.command}: interrupted (a study run again with the same "
              "command continues from its checkpoints)", file=sys.stderr)
        return 130
    except Exception as err:  # one line and an exit status; the traceback with --debug
        if args.debug:
            raise
        status, text = _error_line(err)
        print(f"vibroacoustic {args.command}: {text}"
              + ("" if status == 2 else " (--debug shows where)"), file=sys.stderr)
        return status


def _error_line(err: Exception) -> tuple[int, str]:
    """Exit status and message of an error that ends a command: 2 for bad input (a value
    refused by name, a path that cannot be read or written), 1 for a run that failed."""
    if isinstance(err, OSError) and err.filename is not None:
        return 2, f"{err.filename}: {err.strerror or err}"
    if isinstance(err, ValueError):  # the package refuses bad values by name
        return 2, str(err)
    return 1, f"{type(err).__name__}: {err}"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
