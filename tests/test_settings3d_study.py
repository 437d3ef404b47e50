"""The 3D settings study's command line: variants parse, bad ones are refused by name."""

import pytest

from solvers.plasticity.studies.settings3d import parse_variant, run_key


def test_a_variant_parses_to_typed_settings():
    assert parse_variant("ppc=1, flip=0.99,d=3") == {"ppc": 1, "flip": 0.99, "d": 3.0}
    assert parse_variant("") == {}


@pytest.mark.parametrize("text", ["cells=4", "ppc", "ppc="])
def test_a_bad_variant_item_is_named(text):
    with pytest.raises(SystemExit, match=text.split("=")[0]):
        parse_variant(text)


def test_the_run_key_ignores_the_order_of_the_settings():
    assert run_key(90.0, 0.0, {"ppc": 1, "d": 3.0}) == run_key(90.0, 0.0, {"d": 3.0, "ppc": 1})
    assert run_key(90.0, 0.0, {"ppc": 1}) != run_key(90.0, 0.0, {"ppc": 2})
