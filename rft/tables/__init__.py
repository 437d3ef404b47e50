"""RFP tables: HDF5 files of alpha(beta, gamma) -- or alpha(beta, gamma, psi), 3D tables --
computed by the plasticity solver.

* :mod:`rft.tables.schema` -- the file layout, reading, writing and validation
  (:func:`read_table`, :func:`create_table`, :class:`RFPTable`, :class:`TableError`);
* :mod:`rft.tables.fit` -- least-squares fit of a table to the Li 2013 Fourier form;
* :mod:`rft.tables.plot` -- alpha_x / alpha_z maps next to the Li generic fit;
* :mod:`rft.tables.compare` -- a table against the Li generic fit (RMS, zero contours, ratios);
* :mod:`rft.tables.symmetry` -- the law's half-turn and mirror symmetries on a grid
  (:func:`grid_orbits`) and tables averaged to obey them exactly (:func:`symmetrize`);
* :mod:`rft.tables.symmetry3d` -- the symmetries of the 3D plate law alpha(beta, gamma, psi) and
  which cases of a 3D grid they give from others (:func:`grid_plan`);
* :mod:`rft.tables.cli` -- ``rft tables show | fit | compare | plot | symmetrize | list``;
* :func:`find_table` -- shipped tables by name (the repository's top-level ``tables/`` folder).

The table backend is :class:`rft.backends.table.TableBackend`; the generation job is
:func:`solvers.sweep.generate` (in ``solvers``, which builds on ``rft``; not the other way).
"""

from importlib import import_module

_LAZY = {
    "RFPTable": "rft.tables.schema",
    "TableError": "rft.tables.schema",
    "read_table": "rft.tables.schema",
    "create_table": "rft.tables.schema",
    "write_table": "rft.tables.schema",
    "save_table": "rft.tables.schema",
    "grid_orbits": "rft.tables.symmetry",
    "symmetrize": "rft.tables.symmetry",
    "angle_grid": "rft.tables.schema",
    "psi_grid": "rft.tables.schema",
    "grid_plan": "rft.tables.symmetry3d",
    "find_table": "rft.tables.shipped",
    "shipped_tables": "rft.tables.shipped",
    "fit_fourier": "rft.tables.fit",
    "FourierFit": "rft.tables.fit",
    "plot_table": "rft.tables.plot",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'rft.tables' has no attribute {name!r}") from None
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
