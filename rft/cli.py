"""The ``rft`` command line.

    rft force MESH --backend NAME [-p KEY=VALUE ...] --position X Y Z --velocity VX VY VZ
              [--angular-velocity WX WY WZ] [--rotation R11 ... R33 | --quaternion W X Y Z]
              [--surface H] [--occlusion] [--json]
    rft backends
    rft demo [--out DIR]
    rft tables ...       (RFP tables; see ``rft tables --help``, in rft.tables.cli;
                          ``rft tables generate`` in solvers.sweep.cli)
    rft check ...        (superposition checker; see ``rft check --help``, in solvers.check.cli)
    rft mpm ...          (plasticity solver; see ``rft mpm --help``, in solvers.plasticity.cli)
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import textwrap

import numpy as np


def _parse_value(text: str):
    """Backend parameter values: numbers where they parse, booleans, else strings."""
    lowered = text.lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def parse_params(pairs: list[str] | None) -> dict:
    """``["zeta=1e6", "medium=poppy_lp"]`` -> ``{"zeta": 1e6, "medium": "poppy_lp"}``."""
    params = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"rft: backend parameter {pair!r} is not KEY=VALUE")
        params[key.strip().replace("-", "_")] = _parse_value(value.strip())
    return params


def rotation_from_args(matrix, quaternion) -> np.ndarray:
    """3x3 rotation from 9 row-major numbers or a (w, x, y, z) quaternion (trimesh/MuJoCo order)."""
    if matrix is not None and quaternion is not None:
        raise SystemExit("rft: give either --rotation or --quaternion, not both")
    if quaternion is not None:
        import trimesh.transformations as tf

        q = np.asarray(quaternion, dtype=float)
        if not np.all(np.isfinite(q)) or np.linalg.norm(q) == 0:
            raise SystemExit(f"rft: --quaternion {quaternion} is not a finite non-zero quaternion")
        return tf.quaternion_matrix(q / np.linalg.norm(q))[:3, :3]
    if matrix is not None:
        return np.asarray(matrix, dtype=float).reshape(3, 3)
    return np.eye(3)


def _cmd_force(args) -> int:
    import rft

    try:
        body = rft.Body(args.mesh, origin=args.origin)
    except NotImplementedError as err:  # trimesh: "file_type 'txt' not supported"
        raise ValueError(f"{args.mesh} is not a mesh file trimesh can read ({err}); give an "
                         f"STL, OBJ, PLY, OFF or GLB file") from None
    if args.backend is None:
        from rft.demo import default_backend

        if args.param:
            raise SystemExit("rft force: -p/--param needs --backend")
        backend = default_backend()
    else:
        backend = rft.get_backend(args.backend, **parse_params(args.param))
    result = rft.wrench(
        body, backend,
        position=args.position, rotation=rotation_from_args(args.rotation, args.quaternion),
        velocity=args.velocity, angular_velocity=args.angular_velocity,
        surface=args.surface, occlusion=args.occlusion,
    )
    force, torque = np.asarray(result.force), np.asarray(result.torque)
    if args.json:
        print(json.dumps({"force": force.tolist(), "torque": torque.tolist(),
                          "units": {"force": "N", "torque": "N m"},
                          "backend": backend.metadata, "mesh": str(args.mesh)}))
    else:
        print(f"backend: {backend!r}")
        print("force  (N):   " + "  ".join(f"{f: .6g}" for f in force))
        print("torque (N m): " + "  ".join(f"{t: .6g}" for t in torque))
    return 0


def _cmd_backends(args) -> int:
    import rft

    backends = rft.list_backends()
    items = backends.items() if isinstance(backends, dict) else ((b, "") for b in backends)
    for name, description in items:
        print(f"{name:12s} {description}")
        guidance = getattr(_backend_class(name), "guidance", "")
        if guidance:
            print(textwrap.fill(guidance, width=100, initial_indent=" " * 13,
                                subsequent_indent=" " * 13))
    return 0


def _backend_class(name):
    from rft.backends import _lookup

    try:
        return _lookup(name)
    except Exception:  # listed as unavailable already
        return None


def _cmd_demo(args) -> int:
    from rft.demo import run_demo

    run_demo(out=args.out)
    return 0


# Sub-commands with parsers of their own, in the modules that implement them: name -> module.
# The library (rft) imports nothing from solvers; only this command line reaches them, lazily.
DELEGATED = {"tables": "rft.tables.cli", "mpm": "solvers.plasticity.cli",
             "check": "solvers.check.cli", "tables generate": "solvers.sweep.cli"}


def _delegate(command: str, argv: list[str]) -> int:
    from importlib import import_module

    if command == "tables" and argv[:1] == ["generate"]:
        command, argv = "tables generate", argv[1:]
    try:
        module = import_module(DELEGATED[command])
    except ImportError as err:  # a missing optional part must not break the rest of the CLI
        raise SystemExit(f"rft {command}: not available ({err})")
    return module.main(argv) or 0


def build_parser() -> argparse.ArgumentParser:
    import rft

    parser = argparse.ArgumentParser(prog="rft", description="Granular resistive force theory.",
                                     formatter_class=HELP_FORMAT)
    parser.add_argument("--version", action="version",
                        version=f"%(prog)s {rft.__version__} (granular-rft)")
    sub = parser.add_subparsers(dest="command", required=True)

    force = sub.add_parser("force", help="force and torque on a mesh in one pose",
                           formatter_class=HELP_FORMAT)
    force.add_argument("mesh", help="mesh file (STL, OBJ, PLY, ...), body frame in metres")
    force.add_argument("--backend", default=None,
                       help="RFP backend name (see `rft backends`); None: the demo's law for "
                            "the seed's glass beads, the shipped table glass_beads_lp")
    force.add_argument("-p", "--param", action="append", metavar="KEY=VALUE",
                       help="backend parameter, repeatable (e.g. -p zeta=1e6)")
    force.add_argument("--position", nargs=3, type=float, required=True, metavar=("X", "Y", "Z"),
                       help="world position of the body origin (m)")
    force.add_argument("--velocity", nargs=3, type=float, required=True,
                       metavar=("VX", "VY", "VZ"), help="velocity of the body origin (m/s)")
    force.add_argument("--angular-velocity", nargs=3, type=float, default=(0.0, 0.0, 0.0),
                       metavar=("WX", "WY", "WZ"), help="angular velocity (rad/s), world frame")
    force.add_argument("--rotation", nargs=9, type=float, metavar="R",
                       help="rotation matrix, 9 numbers row by row")
    force.add_argument("--quaternion", nargs=4, type=float, metavar=("W", "X", "Y", "Z"),
                       help="rotation as a unit quaternion (w, x, y, z)")
    force.add_argument("--origin", nargs=3, type=float, default=None, metavar=("OX", "OY", "OZ"),
                       help="torque reference point in the mesh frame (None: the mesh origin)")
    force.add_argument("--surface", type=float, default=0.0, help="free-surface height (m)")
    force.add_argument("--occlusion", action="store_true", help="drop shadowed faces")
    force.add_argument("--json", action="store_true", help="print JSON")
    force.set_defaults(func=_cmd_force)

    backends = sub.add_parser("backends", help="list the installed RFP backends",
                              formatter_class=HELP_FORMAT)
    backends.set_defaults(func=_cmd_backends)

    demo = sub.add_parser("demo", help="run the demonstration on shipped defaults",
                          formatter_class=HELP_FORMAT)
    demo.add_argument("--out", default="rft-demo", help="folder for the demo's outputs")
    demo.set_defaults(func=_cmd_demo)

    sub.add_parser("tables", help="RFP tables: generate, show, fit, compare, plot, symmetrize "
                   "(see `rft tables -h`)", add_help=False)
    sub.add_parser("check", help="superposition and RFT checks against direct simulation "
                   "(see `rft check -h`)", add_help=False)
    sub.add_parser("mpm", help="plasticity solver: runs and pictures (see `rft mpm -h`)",
                   add_help=False)
    return parser


HELP_FORMAT = argparse.ArgumentDefaultsHelpFormatter  # every option's help shows its default

# Errors that bad input causes: reported as one line, exit status 2.
# (ImportError: an optional extra the command needs is missing; the message names it.)
INPUT_ERRORS = (ValueError, TypeError, FileNotFoundError, KeyError, ArithmeticError, OSError,
                ImportError)


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split())
    return text or type(err).__name__


def main(argv: list[str] | None = None) -> int:
    """Run ``rft`` with ``argv``; every error ends as one line on stderr and a non-zero status
    (2: bad input, 1: anything else; ``RFT_TRACEBACK=1`` shows the traceback instead)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = argv[0] if argv and argv[0] in DELEGATED else None
    if command is None:
        args = build_parser().parse_args(argv)
        command = args.command
    try:
        if command in DELEGATED:
            return _delegate(command, argv[1:])
        return args.func(args)
    except KeyboardInterrupt:
        print(f"rft {command}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if os.environ.get("RFT_TRACEBACK"):
            raise
        if isinstance(err, ArithmeticError):
            print(f"rft {command}: error: numbers out of range ({type(err).__name__}: "
                  f"{_one_line(err)}); check the parameters and their units (SI)",
                  file=sys.stderr)
            return 2
        if isinstance(err, INPUT_ERRORS):
            print(f"rft {command}: error: {_one_line(err)}", file=sys.stderr)
            return 2
        print(f"rft {command}: error: {type(err).__name__}: {_one_line(err)} "
              f"(RFT_TRACEBACK=1 shows where)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
