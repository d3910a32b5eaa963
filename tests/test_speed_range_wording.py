"""The speed-range failure's wording (speed_range._stable_below)."""
from types import SimpleNamespace

import numpy as np

from ambctl.signoff.speed_range import _stable_below


def test_stable_only_at_the_first_speed_is_not_called_up_to_it():
    # a loop stable at standstill and unstable from the next speed on was reported
    # "stable up to 0 rpm"; it says "only at" the first speed, "up to" any later one
    speeds = np.array([0.0, 5000.0, 10000.0])
    first = SimpleNamespace(speeds_rpm=speeds, stable_up_to_rpm=0.0)
    later = SimpleNamespace(speeds_rpm=speeds, stable_up_to_rpm=5000.0)
    assert _stable_below(first) == "stable only at 0 rpm"
    assert _stable_below(later) == "stable up to 5000 rpm"
