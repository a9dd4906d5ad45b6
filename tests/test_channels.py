"""The 3-D channel contract: names, tach by index or name, one-line errors."""

import pytest

from diagnose.channels import channel_layout


def test_default_names_and_tach_by_index():
    lay = channel_layout(5, None, -1)
    assert lay.names == ("ch0", "ch1", "ch2", "ch3")
    assert lay.accelerometers == (0, 1, 2, 3)
    assert lay.tach == 4


def test_tach_by_name_and_none():
    names = ("acc_pinion_x", "tach", "acc_gear_y")
    lay = channel_layout(3, names, "tach")
    assert lay.names == ("acc_pinion_x", "acc_gear_y") and lay.tach == 1
    assert channel_layout(3, names, None).accelerometers == (0, 1, 2)


@pytest.mark.parametrize(
    ("n", "channels", "tach", "match"),
    [
        (3, ("a", "b"), None, "channels names 2 row"),
        (2, ("a", "a"), None, "distinct"),
        (2, ("a", "b"), "tach", "is not one of the channels"),
        (2, None, 2, "outside the 2 channel"),
        (2, None, 1.0, "tach must be a channel index"),
        (1, None, 0, "no accelerometer"),
        (2, "ab", None, "sequence of names"),
    ],
)
def test_errors(n, channels, tach, match):
    with pytest.raises(ValueError, match=match):
        channel_layout(n, channels, tach)
