import importlib

import pytest


def test_import_is_lazy_and_cheap():
    rft = importlib.import_module("rft")
    assert rft.__version__
    assert "Body" in dir(rft)


def test_unknown_attribute_raises():
    import rft

    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        rft.nope
