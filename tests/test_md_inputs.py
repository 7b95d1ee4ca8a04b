"""Bad input to explicit_md.run is an InputError with a clear one-line message."""

import math

import pytest

from needlebath import explicit_md
from needlebath.scene import InputError, Scene


@pytest.mark.parametrize("kwargs, match", [
    ({"box": 3.0}, "box"),
    ({"box": float("nan")}, "box"),
    ({"box": -10}, "box"),
    ({"walls": "sticky"}, "walls"),
    ({"replicas": 0}, "replicas"),
    ({"replicas": -4}, "replicas"),
    ({"replicas": 2.5}, "replicas"),
    ({"workers": 0}, "workers"),
    ({"collapse_speed": -0.1}, "collapse_speed"),
    ({"collapse_speed": float("nan")}, "collapse_speed"),
    ({"collapse_speed": 0.0}, "collapse_speed"),
    ({"burn_in_collisions": -1}, "burn_in_collisions"),
    ({"burn_in_time": -1.0}, "burn_in_time"),
    ({"box": 5000.0}, "bath points"),
])
def test_bad_keywords(kwargs, match):
    with pytest.raises(InputError, match=match):
        explicit_md.run(Scene(0.5), 1000, **kwargs)


@pytest.mark.parametrize("collisions", [0, -5, 1.5, float("nan"), "many", 10**13])
def test_bad_collision_counts(collisions):
    with pytest.raises(InputError, match="collisions"):
        explicit_md.run(Scene(0.5), collisions)


def test_bad_scene():
    with pytest.raises(InputError, match="density"):
        Scene(0.5, density=0.0)
    with pytest.raises(InputError, match="density"):
        Scene(0.5, density=math.nan)
    with pytest.raises(InputError, match="scene"):
        explicit_md.run({"restitution": 0.5}, 1000)
    with pytest.raises(InputError, match="no bath point"):
        explicit_md.run(Scene(0.5, density=1e-4), 1000)


@pytest.mark.parametrize("kwargs", [{"box": 2}, {"replicas": 0}, {"walls": "sticky"},
                                    {"collapse_speed": 0.0}])
def test_messages_are_one_line(kwargs):
    with pytest.raises(InputError) as info:  # fails if nothing is raised
        explicit_md.run(Scene(0.5), 1000, **kwargs)
    assert str(info.value) and "\n" not in str(info.value)


def test_relax_needs_two_replicas():
    with pytest.raises(InputError, match="replicas"):
        explicit_md.relax(Scene(0.5), 1.0, 1.0, [0.0, 1.0], replicas=1)


def test_elastic_needle_accepts_no_regularisation():
    r = explicit_md.run(Scene(1.0, density=0.5), 1000, replicas=2, collapse_speed=0.0, burn_in_collisions=0)
    assert r.cost.collisions == 1000 and r.burn_in_collisions == 0
