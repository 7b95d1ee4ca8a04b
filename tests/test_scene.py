"""The scene validates every field and names it in the error."""

import math

import pytest

from needlebath.scene import InputError, Scene


def test_defaults_are_the_papers_homogeneous_needle():
    s = Scene(0.5)
    assert (s.mass_ratio, s.inertia, s.density, s.temperature) == (1.0, 1.0 / 12.0, 1.0, 1.0)
    # k = L^2 / (4 I (1/m + 1/M)) = 1 / (4/12 * 2) = 1.5
    assert s.k == pytest.approx(1.5, rel=1e-15)


@pytest.mark.parametrize("field, value, fragment", [
    ("restitution", 1.5, "restitution"),
    ("restitution", -0.1, "restitution"),
    ("restitution", math.nan, "restitution"),
    ("mass_ratio", 0.0, "mass ratio"),
    ("mass_ratio", -1.0, "mass ratio"),
    ("mass_ratio", math.inf, "mass ratio"),
    ("inertia", 0.0, "inertia"),
    ("density", -2.0, "density"),
    ("temperature", math.nan, "temperature"),
    ("inertia", "abc", "inertia"),
])
def test_bad_fields_are_named(field, value, fragment):
    kwargs = {"restitution": 0.5, field: value}
    with pytest.raises(InputError, match=fragment):
        Scene(**kwargs)


def test_alpha_ends_are_allowed():
    assert Scene(0.0).alpha == 0.0 and Scene(1.0).alpha == 1.0


def test_scene_is_frozen_and_round_trips():
    s = Scene(0.9, mass_ratio=0.01, inertia=1 / 16, density=0.1)
    with pytest.raises(AttributeError):
        s.restitution = 0.3
    assert Scene.from_dict(s.to_dict()) == s
    with pytest.raises(InputError, match="unknown"):
        Scene.from_dict({"restitution": 0.5, "colour": 1})
