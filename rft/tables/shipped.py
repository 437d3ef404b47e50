"""Shipped RFP tables, found by name.

A table named ``NAME`` is the file ``NAME.h5`` in the first folder of the search path that has
one:

1. the folders in the environment variable ``RFT_TABLES_PATH`` (separated by ``os.pathsep``,
   ``:`` on Linux and macOS), for tables of your own or a non-editable install;
2. the repository's top-level ``tables/`` folder, found next to the ``rft`` package. This is
   where shipped tables live; it is found when ``rft`` is imported from a source checkout,
   directly or through an editable install (``pip install -e .``), because then the package
   sits in the checkout. A wheel does not carry ``tables/``: point ``RFT_TABLES_PATH`` at a
   copy of it.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["search_path", "shipped_tables", "find_table", "SUFFIX"]

SUFFIX = ".h5"


def search_path() -> list[Path]:
    """Folders searched for named tables, in order (see the module docstring)."""
    folders = [Path(p) for p in os.environ.get("RFT_TABLES_PATH", "").split(os.pathsep) if p]
    import rft

    folders.append(Path(rft.__file__).resolve().parent.parent / "tables")
    return folders


def shipped_tables() -> dict[str, Path]:
    """Named tables on the search path: ``name -> file`` (first folder wins)."""
    found: dict[str, Path] = {}
    for folder in search_path():
        if folder.is_dir():
            for file in sorted(folder.glob("*" + SUFFIX)):
                found.setdefault(file.name[: -len(SUFFIX)], file)
    return found


def find_table(name: str) -> Path:
    """The file of the named table.

    Raises
    ------
    FileNotFoundError
        Unknown name; the message lists the tables that exist and where it looked.
    """
    tables = shipped_tables()
    if name in tables:
        return tables[name]
    known = ", ".join(sorted(tables)) or "(none)"
    where = ", ".join(str(p) for p in search_path())
    raise FileNotFoundError(f"no RFP table named {name!r}; shipped tables: {known} "
                            f"(searched {where}; add folders with RFT_TABLES_PATH)")
