"""Registry of RFP backends (in the style of xarray's ``backends/plugins.py``).

Backends come from three places, looked up by name:

1. the built-ins of this package (``li2013``, ``rft3d``, ``dynamic``, ``table``), each
   imported when first asked for;
2. third-party packages, through the entry-point group ``rft.backends``: in the plugin's
   ``pyproject.toml``::

       [project.entry-points."rft.backends"]
       mylaw = "mypackage.mymodule:MyBackend"

   The class should subclass :class:`rft.Backend` (it needs at least an ``alpha`` method);
3. :func:`register_backend` at run time.

The plugins are found once and cached. A plugin that fails to import is skipped with a
RuntimeWarning naming it and the error, so one broken package cannot break ``rft``. A plugin
that reuses a built-in name is skipped with a warning too.

>>> from rft.backends import get_backend, list_backends
>>> sorted(list_backends())                                        # doctest: +SKIP
['dynamic', 'li2013', 'rft3d', 'table']
>>> get_backend("li2013", zeta=1e6)                                # doctest: +SKIP
Li2013(zeta=1000000.0)
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import inspect
import warnings

from rft.backends.base import Backend

__all__ = ["get_backend", "list_backends", "register_backend", "Backend", "ENTRY_POINT_GROUP"]

ENTRY_POINT_GROUP = "rft.backends"

# Built-ins as "module:Class", each imported only when first asked for.
_BUILTINS = {
    "li2013": "rft.backends.li2013:Li2013",
    "rft3d": "rft.backends.rft3d:RFT3D",
    "dynamic": "rft.backends.dynamic:Dynamic",
    "table": "rft.backends.table:TableBackend",
}
# Names kept for built-ins still to come: no plugin or run-time registration may take them
# (add the name here before its module lands, then move it to _BUILTINS).
_RESERVED = frozenset() - set(_BUILTINS)

_runtime: dict[str, type] = {}  # register_backend()


def _import_object(spec):
    module, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module), attr)


def _entry_points():
    """Entry points of the ``rft.backends`` group (Python 3.10+ selection API)."""
    return importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)


def _looks_like_backend(cls):
    return isinstance(cls, type) and callable(getattr(cls, "alpha", None))


def _load_plugins(taken):
    """Plugin classes by name; broken or conflicting plugins are skipped with a warning."""
    plugins = {}
    for ep in _entry_points():
        where = f"rft backend plugin {ep.name!r} ({ep.value})"
        if ep.name in taken or ep.name in _RESERVED or ep.name in plugins:
            warnings.warn(f"{where} ignored: the name {ep.name!r} is already taken",
                          RuntimeWarning, stacklevel=4)
            continue
        try:
            cls = ep.load()
        except Exception as error:  # a broken plugin must not break rft
            warnings.warn(f"{where} failed to load and is skipped: "
                          f"{type(error).__name__}: {error}", RuntimeWarning, stacklevel=4)
            continue
        if not _looks_like_backend(cls):
            warnings.warn(f"{where} is skipped: {cls!r} is not a class with an alpha() method",
                          RuntimeWarning, stacklevel=4)
            continue
        plugins[ep.name] = cls
    return plugins


@functools.lru_cache(maxsize=1)
def _plugins():
    """Plugin backend classes by name (entry points read once, then cached)."""
    return _load_plugins(taken=set(_BUILTINS))


@functools.lru_cache(maxsize=None)
def _builtin(name):
    return _import_object(_BUILTINS[name])


def _names():
    """Every registered name, built-ins first."""
    plugins = _plugins()
    extra = [k for k in _runtime if k not in _BUILTINS and k not in plugins]
    return [*_BUILTINS, *plugins, *extra]


def _lookup(name):
    """The class registered as ``name`` (run-time registrations shadow the others)."""
    if name in _runtime:
        return _runtime[name]
    if name in _BUILTINS:
        return _builtin(name)
    return _plugins()[name]


def _clear_cache():
    """Forget the cached plugins (e.g. after installing one in a running session)."""
    _plugins.cache_clear()


def _describe(cls):
    text = getattr(cls, "description", "") or (inspect.getdoc(cls) or "").strip()
    return text.splitlines()[0] if text else ""


def list_backends():
    """The installed backends.

    Returns
    -------
    dict
        ``name -> one-line description``: built-ins first, then plugins and run-time
        registrations. A built-in whose module fails to import is listed with a description
        that starts with "unavailable" (and a RuntimeWarning), so that the listing never fails.
    """
    found = {}
    for name in _names():
        try:
            found[name] = _describe(_lookup(name))
        except Exception as error:
            warnings.warn(f"rft backend {name!r} is unavailable: {type(error).__name__}: "
                          f"{error}", RuntimeWarning, stacklevel=2)
            found[name] = f"unavailable ({type(error).__name__}: {error})"
    return found


def _accepted_parameters(cls):
    """Names ``cls(...)`` accepts as keywords, or None when it takes ``**kwargs``."""
    signature = inspect.signature(cls)
    kinds = {p.kind for p in signature.parameters.values()}
    if inspect.Parameter.VAR_KEYWORD in kinds:
        return None
    return [p.name for p in signature.parameters.values()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


def check_parameters(name, cls, params):
    """Raise TypeError if ``params`` holds a keyword that backend ``cls`` does not accept."""
    accepted = _accepted_parameters(cls)
    if accepted is None:
        return
    unknown = [k for k in params if k not in accepted]
    if unknown:
        plural = "s" if len(unknown) > 1 else ""
        raise TypeError(f"backend {name!r} got unknown parameter{plural} "
                        f"{', '.join(map(repr, unknown))}; accepted parameters: "
                        f"{', '.join(accepted) or '(none)'}")


def get_backend(name, /, **params):
    """A backend instance by registry name.

    Parameters
    ----------
    name : str or Backend
        Registry name (see :func:`list_backends`). A Backend instance is returned unchanged
        (without parameters), so functions can accept either.
    **params
        Parameters of that backend, e.g. ``zeta=1e6`` for ``"li2013"``. (``name`` is
        positional-only, so a backend may itself take a parameter called ``name``.)

    Returns
    -------
    Backend

    Raises
    ------
    ValueError
        If no backend has that name (the message lists the installed ones), or a parameter
        value is invalid (the message names the parameter).
    TypeError
        If a parameter is not one the backend accepts (the message lists the accepted ones).
    """
    if isinstance(name, Backend):
        if params:
            raise TypeError("get_backend(instance) takes no parameters: the instance is "
                            "already built")
        return name
    if not isinstance(name, str):
        raise TypeError(f"backend name must be a string, got {type(name).__name__}")
    names = _names()
    if name not in names:
        raise ValueError(f"unknown backend {name!r}; installed backends: {', '.join(names)}")
    cls = _lookup(name)
    check_parameters(name, cls, params)
    return cls(**params)


def register_backend(name, cls, *, replace=False):
    """Register a backend class under ``name`` for this process.

    Parameters
    ----------
    name : str
        Registry name.
    cls : type
        Backend class (normally a subclass of :class:`rft.Backend`) with an ``alpha`` method.
    replace : bool, default False
        Allow replacing an existing run-time registration or shadowing an installed backend.

    Raises
    ------
    ValueError
        If the name is taken (and ``replace`` is false) or reserved for a coming built-in.
    TypeError
        If ``cls`` is not a class with an ``alpha`` method.
    """
    if not isinstance(name, str) or not name:
        raise TypeError("backend name must be a non-empty string")
    if not _looks_like_backend(cls):
        raise TypeError(f"{cls!r} is not a backend class (a class with an alpha() method)")
    if name in _RESERVED:
        raise ValueError(f"backend name {name!r} is reserved for a built-in backend")
    if name in _names() and not replace:
        raise ValueError(f"backend {name!r} is already registered; pass replace=True "
                         f"to replace it")
    _runtime[name] = cls
