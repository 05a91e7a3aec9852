"""The scenes are grouped by kind (mesocontact.scenes.collisions, .calibrations,
.packings, .crosschecks); each module's earlier name, mesocontact.scenes.<module>, is
still that same module (scripts written before the grouping keep working)."""

import importlib

import pytest

from mesocontact.scenes import _GROUP_OF


@pytest.mark.parametrize("name", sorted(_GROUP_OF))
def test_earlier_module_names_are_the_grouped_modules(name):
    old = importlib.import_module(f"mesocontact.scenes.{name}")
    new = importlib.import_module(f"mesocontact.scenes.{_GROUP_OF[name]}.{name}")
    assert old is new
    scenes = importlib.import_module("mesocontact.scenes")
    assert getattr(scenes, name) is new
