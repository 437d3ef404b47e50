"""Reports of checker runs: a markdown summary, a JSON file with every number, and plots.

``write_report(sections, out)`` with ``sections = {group: {medium: [CaseResult, ...]}}``
(e.g. ``{"V 135 deg": {"granular": [...], "viscous": [...]}}``) writes

* ``OUT/report.md``: the seed-style table (case, granular error, viscous error; all cases and
  leading-only), per-case tables, and the plots;
* ``OUT/results.json``: summaries and every case (:meth:`CaseResult.as_dict`);
* ``OUT/forces_<group>_<medium>.png``: forces against orientation, direct (solid) against the
  parts superposed (dashed) and RFT (dotted), grey where a part is not on the leading surface
  (as the seed's Fig. 4);
* ``OUT/perimeter_<case>.png``: traction along the perimeter, RFT per element (red) and the
  simulation (blue, where the medium gives it), resultants at the centre (as the seed's Fig. 3).
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess

import numpy as np

from solvers.check.checker import summarise
from solvers.check.types import _jsonable

__all__ = ["write_report", "relative_paths", "repository_root", "SEED_ERRORS"]

# The seed's mean errors (3D, superposition of the two plates against the whole), for the table.
# "granular_rft": the RFT error of the seed's granular 3D V.
SEED_ERRORS = {"V 135 deg": {"granular": 0.073, "granular_leading": 0.039, "granular_rft": 0.07,
                             "viscous": 0.36},
               "flat 180 deg": {"granular": 0.065, "viscous": 0.42}}


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9-]+", "_", text).strip("_").lower()  # keep signs: -45 != 45


def _pct(value) -> str:
    return "" if value is None else f"{100 * value:.1f} %"


def write_report(sections, out, *, title="RFT superposition check", notes="", extra=None,
                 plots=True) -> dict:
    """Write the markdown, JSON and plots of a set of checked sweeps.

    Parameters
    ----------
    sections : dict
        ``{group: {medium: list of CaseResult}}``.
    out : str or path-like
        Folder (created).
    title : str
    notes : str
        Markdown paragraph(s) put under the title (settings, caveats).
    extra : dict, optional
        More JSON-ready numbers (e.g. the garden-hoe scaling) stored under ``"extra"``; a
        ``"scaling"`` entry is also tabulated and plotted.
    plots : bool

    Returns
    -------
    dict
        Paths written: ``markdown``, ``json``, ``plots`` (list).
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    notes = relative_paths(notes, out)
    summaries = {g: {m: summarise(rs) for m, rs in media.items()} for g, media in sections.items()}
    pictures = []
    if plots:
        pictures = _plots(sections, out, extra)
    document = {"title": title, "notes": notes, "summaries": summaries,
                "sections": {g: {m: [r.as_dict() for r in rs] for m, rs in media.items()}
                             for g, media in sections.items()},
                "seed_errors": SEED_ERRORS, "extra": _jsonable(extra or {})}
    document = relative_paths(document, out)
    json_path = out / "results.json"
    json_path.write_text(json.dumps(document, indent=1, allow_nan=True))
    md_path = out / "report.md"
    md_path.write_text(_markdown(title, notes, sections, summaries, pictures, extra))
    return {"markdown": str(md_path), "json": str(json_path), "plots": [str(p) for p in pictures]}


# An absolute path in text: a "/" not preceded by a word character (so N/m^3 is not one), then
# at least two components.
_ABSOLUTE = re.compile(r"(?<![\w.~/:])/(?:[\w.+@-]+/)+[\w.+@-]+")


def repository_root() -> pathlib.Path | None:
    """The git checkout of the working directory, if any (reports name paths relative to it)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return pathlib.Path(out.stdout.strip()).resolve() if out.returncode == 0 else None


def relative_paths(value, out, root=None):
    """``value`` (text, or JSON-like containers of it) with absolute paths made relative.

    A path inside the repository (:func:`repository_root`) is given relative to it; any other
    (a temporary folder) relative to the report folder ``out``. Reports so never carry a
    machine's absolute paths.
    """
    root = repository_root() if root is None else root
    out = pathlib.Path(out).resolve()

    def shorten(match):
        path = pathlib.Path(match.group(0))
        if root is not None and path.is_relative_to(root):
            return path.relative_to(root).as_posix()
        return pathlib.Path(os.path.relpath(path, out)).as_posix()

    def walk(v):
        if isinstance(v, str):
            return _ABSOLUTE.sub(shorten, v)
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [walk(x) for x in v]
        return v

    return walk(value)


# --------------------------------------------------------------------------- markdown

def _markdown(title, notes, sections, summaries, pictures, extra) -> str:
    lines = [f"# {title}", ""]
    if notes:
        lines += [notes.strip(), ""]
    columns = _media_columns(summaries)
    lines += ["## Errors, mean over each sweep", "",
              "Superposition: |F - F_parts| / |F| (F_parts: each part alone, same pose and motion). "
              "RFT: |F - F_RFT| / |F|. \"leading\": cases where every part is on the leading "
              "surface (the seed's non-grey orientations).", "",
              "| case | " + "".join(f"{m} superposition (all / leading) | {m} RFT (all / leading) | "
                                  for m in columns) + "seed |",
              "|---|" + "---|---|" * len(columns) + "---|"]
    for group, media in summaries.items():
        cells = []
        for medium in columns:
            s = media.get(medium)
            if s is None:
                cells += ["", ""]
                continue
            cells.append(f"{_pct(s['superposition_error'])} / "
                         f"{_pct(s['superposition_error_all_leading'])} (n={s['cases']})")
            cells.append(f"{_pct(s['rft_error'])} / {_pct(s['rft_error_all_leading'])}")
        seed = SEED_ERRORS.get(group, {})
        seed_text = ", ".join(f"{k} {_pct(v)}" for k, v in seed.items())
        lines.append(f"| {group} | " + " | ".join(cells) + f" | {seed_text} |")
    lines.append("")
    lines += _parts_alone_table(summaries, columns)
    lines += _alignment_table(sections)
    for group, media in sections.items():
        for medium, results in media.items():
            lines += _case_table(group, medium, results)
    if extra and "scaling" in extra:
        lines += _scaling_table(extra["scaling"])
    if pictures:
        lines += ["## Plots", ""]
        lines += [f"![{p.stem}]({p.name})" for p in pictures]
        lines.append("")
    return "\n".join(lines)


def _parts_alone_table(summaries, columns):
    """RFT against the parts simulated alone, |F_parts - F_RFT| / |F_parts|: the local law's
    own miss, apart from the parts' interaction (which the superposition error measures)."""
    rows = [f"| {group} | {medium} | {_pct(s['rft_parts_error'])} / "
            f"{_pct(s['rft_parts_error_all_leading'])} |"
            for group, media in summaries.items() for medium in columns
            if (s := media.get(medium)) is not None and s.get("rft_parts_error") is not None]
    if not rows:
        return []
    return ["RFT against the parts alone, |F_parts - F_RFT| / |F_parts|: the local law's own "
            "miss, apart from the parts' interaction.", "",
            "| case | medium | RFT vs parts alone (all / leading) |", "|---|---|---|", *rows, ""]


def _media_columns(summaries):
    """Media of the summary table, those present: plane-strain granular, 3D granular, viscous,
    then any others."""
    present = {m for media in summaries.values() for m in media}
    order = ["granular", "granular3d", "viscous"]
    return [m for m in order if m in present] + sorted(present - set(order))


def _by_alignment(results):
    """{alignment: results} where the cases carry more than one V alignment, else {}."""
    groups = {}
    for r in results:
        groups.setdefault(r.parameters.get("alignment"), []).append(r)
    return groups if len(groups) > 1 else {}


def _alignment_table(sections):
    """Errors per V alignment, for sweeps that hold both (3D V cases)."""
    rows = []
    for group, media in sections.items():
        for medium, results in media.items():
            for alignment, some in _by_alignment(results).items():
                s = summarise(some)
                rows.append(f"| {group} | {medium} | {alignment} | "
                            f"{_pct(s['superposition_error'])} / "
                            f"{_pct(s['superposition_error_all_leading'])} (n={s['cases']}) | "
                            f"{_pct(s['rft_error'])} / {_pct(s['rft_error_all_leading'])} |")
    if not rows:
        return []
    return ["### By alignment", "",
            "| case | medium | alignment | superposition (all / leading) | RFT (all / leading) |",
            "|---|---|---|---|---|", *rows, ""]


def _case_table(group, medium, results):
    lines = [f"### {group}, {medium}", "",
             "| case | leading | F | F_parts | F_RFT | superposition | RFT | RFT vs parts alone |",
             "|---|---|---|---|---|---|---|---|"]
    mirrored = 0
    for r in results:
        vec = lambda f: "(" + ", ".join(f"{x:.4g}" for x in f) + ")"  # noqa: E731
        rft_force = "" if r.rft is None else vec(r.rft.force)
        sup = _pct(r.superposition_error) if r.alone else ""
        name = r.name
        if "mirror_image_of" in r.whole.meta:
            mirrored += 1
            name += " *"
        lines.append(f"| {name} | {'yes' if r.all_leading else 'no'} | {vec(r.force)} | "
                     f"{vec(r.force_parts) if r.alone else ''} | {rft_force} | {sup} | "
                     f"{_pct(r.rft_error)} | {_pct(r.rft_parts_error)} |")
    unit = "N/m (per metre of thickness)" if results and results[0].motion.dimension == 2 else "N"
    note = (f" * ({mirrored}): the direct runs are the mirror image in y of another case's, "
            "not simulated again." if mirrored else "")
    return lines + ["", f"Forces in {unit}.{note}", ""]


def _scaling_table(scaling):
    lines = ["## Garden-hoe scaling: force against plate size L", "",
             "| medium | L (m) | force | fitted exponent | expected |", "|---|---|---|---|---|"]
    for medium, s in scaling.items():
        sizes = ", ".join(f"{x:g}" for x in s["sizes_m"])
        forces = ", ".join(f"{x:.4g}" for x in s["force"])
        lines.append(f"| {medium} | {sizes} | {forces} ({s['unit']}) | {s['exponent']:.3f} | "
                     f"{s['expected']} |")
    return lines + [""]


# --------------------------------------------------------------------------- plots

def _plots(sections, out, extra):
    import matplotlib

    matplotlib.use("Agg")
    pictures = []
    for group, media in sections.items():
        for medium, results in media.items():
            if results and all("phi_deg" in r.parameters for r in results) and len(results) > 1:
                split = _by_alignment(results)
                if split:
                    pictures += [_orientation_plot(f"{group} {alignment}", medium, some, out)
                                 for alignment, some in split.items() if len(some) > 1]
                else:
                    pictures.append(_orientation_plot(group, medium, results, out))
            for r in results:
                if r.motion.dimension == 2 and r.rft is not None and \
                        r.parameters.get("shape") in ("circle", "diamond"):
                    pictures.append(_perimeter_plot(r, out))
    if extra and "scaling" in extra:
        pictures.append(_scaling_plot(extra["scaling"], out))
    return pictures


def _orientation_plot(group, medium, results, out):
    import matplotlib.pyplot as plt

    order = np.argsort([r.parameters["phi_deg"] for r in results])
    results = [results[i] for i in order]
    phi = np.array([r.parameters["phi_deg"] for r in results])
    force = np.array([r.force for r in results])
    parts = np.array([r.force_parts if r.alone else np.full_like(r.force, np.nan)
                      for r in results])
    rft = np.array([r.rft.force if r.rft is not None else np.full_like(r.force, np.nan)
                    for r in results])
    names = ["x", "z"] if force.shape[1] == 2 else ["x", "y", "z"]
    colours = {"x": "k", "y": "tab:blue", "z": "tab:red"}
    fig, ax = plt.subplots(figsize=(7, 4.2))
    step = np.median(np.diff(phi)) if len(phi) > 1 else 15.0
    for p, r in zip(phi, results):
        if not r.all_leading:
            ax.axvspan(p - step / 2, p + step / 2, color="0.88", lw=0)
    for k, name in enumerate(names):
        c = colours[name]
        ax.plot(phi, force[:, k], "-o", color=c, ms=4, label=f"F{name} direct")
        ax.plot(phi, parts[:, k], "--", color=c, label=f"F{name} parts superposed")
        if np.isfinite(rft[:, k]).any() and medium.startswith("granular"):
            ax.plot(phi, rft[:, k], ":", color=c, label=f"F{name} RFT")
    unit = "N/m" if force.shape[1] == 2 else "N"
    ax.set_xlabel("orientation phi (deg)")
    ax.set_ylabel(f"force ({unit})")
    ax.set_title(f"{group}, {medium}: direct (solid), parts superposed (dashed)"
                 + (", RFT (dotted)" if medium.startswith("granular") else ""), fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = out / f"forces_{_slug(group)}_{medium}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def outline_frame(element_s, element_normal, at_s):
    """(normal, tangent), each (n, 2), of the outline at arc lengths ``at_s``: those of the RFT
    element whose centre is the first at or after each (the perimeter plot resolves the
    simulation's bins on them; ``solvers.check.studies.perimeter_agreement`` too). The tangent
    is the normal turned a quarter counter-clockwise, the direction of increasing arc length."""
    normal = np.asarray(element_normal)[np.searchsorted(element_s, at_s)
                                        .clip(0, len(element_s) - 1)]
    return normal, np.column_stack([-normal[:, 1], normal[:, 0]])


def _perimeter_plot(result, out):
    """Outline with traction arrows (left) and normal/tangential traction along it (right)."""
    import matplotlib.pyplot as plt

    e = result.rft.elements
    point, traction = np.asarray(e["point"]), np.asarray(e["traction"])
    normal, lead = np.asarray(e["normal"]), np.asarray(e["leading"])
    per = result.whole.perimeter
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 5))
    ax.plot(*np.vstack([point, point[:1]]).T, color="0.5", lw=1)
    size = 0.5 * np.ptp(point, axis=0).max()
    peak = max(np.abs(traction).max(), 1e-30)
    scale = 0.6 * size / peak
    every = max(1, len(point) // 36)  # about as many RFT arrows as simulation bins
    sel = np.flatnonzero(lead)[::every]
    # arrows end on the perimeter: the traction the medium puts on the body there
    ax.quiver(*point[sel].T, *(traction[sel] * scale).T, color="tab:red", angles="xy",
              scale_units="xy", scale=1, width=0.005, pivot="tip", label="RFT per element")
    if per is not None:
        ax.quiver(*np.asarray(per["point"]).T, *(np.asarray(per["traction"]) * scale).T,
                  color="tab:blue", angles="xy", scale_units="xy", scale=1, width=0.005,
                  pivot="tip", alpha=0.8, label="simulation (grid momentum exchange)")
    centre = result.whole.position
    ref = max(np.linalg.norm(result.force), np.linalg.norm(result.rft.force), 1e-30)
    for f, c, lab in ((result.force, "tab:blue", "resultant, simulation"),
                      (result.rft.force, "tab:red", "resultant, RFT")):
        ax.annotate("", centre + np.asarray(f) / ref * 1.5 * size, centre,
                    arrowprops=dict(arrowstyle="-|>", color=c, lw=2.5))
        ax.plot([], [], color=c, lw=2.5, label=lab)
    v = result.motion.velocity / np.linalg.norm(result.motion.velocity)
    ax.annotate("", centre + 2.4 * size * v, centre + 1.8 * size * v,
                arrowprops=dict(arrowstyle="->", color="k", lw=1.5))
    ax.text(*(centre + 2.5 * size * v), "v")
    ax.set_aspect("equal")
    lim = 2.8 * size
    ax.set_xlim(centre[0] - lim, centre[0] + lim)
    ax.set_ylim(centre[1] - lim, centre[1] + lim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{result.name}: traction on the perimeter", fontsize=10)

    s = np.asarray(e["s"])
    _, tangent = outline_frame(s, normal, s)
    ax2.plot(s, np.einsum("ij,ij->i", traction, normal), "-", color="tab:red",
             label="RFT, normal")
    ax2.plot(s, np.einsum("ij,ij->i", traction, tangent), "--", color="tab:red",
             label="RFT, tangential")
    if per is not None:
        bin_normal, bin_tangent = outline_frame(s, normal, np.asarray(per["s"]))
        t_sim = np.asarray(per["traction"])
        ax2.plot(per["s"], np.einsum("ij,ij->i", t_sim, bin_normal), "o-", color="tab:blue",
                 ms=3, label="simulation, normal")
        ax2.plot(per["s"], np.einsum("ij,ij->i", t_sim, bin_tangent), "s--", color="tab:blue",
                 ms=3, label="simulation, tangential")
    ax2.axhline(0.0, color="0.7", lw=0.8)
    ax2.set_xlabel("arc length along the outline, counter-clockwise (m)")
    ax2.set_ylabel("traction (Pa = N/m per m of perimeter)")
    ax2.legend(fontsize=7)
    ax2.set_title(f"|F - F_RFT|/|F| = {_pct(result.rft_error)}", fontsize=10)
    fig.tight_layout()
    path = out / f"perimeter_{_slug(result.name)}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _scaling_plot(scaling, out):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for medium, s in scaling.items():
        sizes, force = np.asarray(s["sizes_m"]), np.asarray(s["force"])
        ax.loglog(sizes, force / force[-1], "o-", label=f"{medium}: exponent {s['exponent']:.2f}")
    ax.set_xlabel("plate size L (m)")
    ax.set_ylabel("force / force at largest L")
    ax.set_title("garden hoe: granular (per width, plane strain) ~ L^2, viscous (square) ~ L",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = out / "scaling.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
