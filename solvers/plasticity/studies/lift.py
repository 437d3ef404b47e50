"""Drag-induced lift of a horizontal plate dragged horizontally, alpha(0, 0): how it depends on
plate thickness, edge shape, contact, travel, speed and resolution (Li 2013 generic fit:
alpha_z(0, 0) = 0.375 alpha_z(0, pi/2), alpha_x(0, 0) = 0.136 alpha_z(0, pi/2)).

Run:  python -m solvers.plasticity.studies.lift
"""


from solvers.plasticity import GLASS_BEADS, rfp

L, DEPTH = 0.05, 0.1
VARIANTS = [  # (label, keyword arguments of rfp)
    ("8 cells, 2.5 dx thick (0.31 L), rough", dict(cells_per_length=8)),
    ("8 cells, 2.5 dx, rounded ends", dict(cells_per_length=8, rounded=True)),
    ("8 cells, 2.5 dx, coulomb mu_w=0.2", dict(cells_per_length=8, contact="coulomb", mu_w=0.2)),
    ("8 cells, travel 1.0 L", dict(cells_per_length=8, travel=1.0)),
    ("8 cells, speed 0.05 m/s", dict(cells_per_length=8, speed=0.05)),
    ("12 cells, 2 dx thick (0.17 L)", dict(cells_per_length=12, thickness=2 * L / 12)),
    ("12 cells, 4 dx thick (0.33 L)", dict(cells_per_length=12, thickness=4 * L / 12)),
]


def main():
    print(f"{'variant':40s} {'alpha_x':>8s} {'alpha_z':>8s} (N/cm^3)  wall s")
    for label, kw in VARIANTS:
        kw.setdefault("threads", 1)
        r = rfp(0.0, 0.0, GLASS_BEADS, length=L, depth=DEPTH, **kw)
        print(f"{label:40s} {r.alpha_x / 1e6:8.4f} {r.alpha_z / 1e6:8.4f} +-{r.stderr_z / 1e6:.4f}  "
              f"{r.metadata['wall_time']:6.1f}", flush=True)


if __name__ == "__main__":
    main()
