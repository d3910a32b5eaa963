"""advice.current_warning on every form of a bearing's bias (a crash found on the UFU rig)."""
from pathlib import Path

from ambctl.advice import CURRENT_RATIO, current_warning
from ambctl.config import load

UFU = Path(__file__).parent.parent / "configs" / "ufu_amb_rig.yaml"


def test_current_warning_on_a_bias_given_by_turns_and_pole_area():
    # the UFU rig's bearings give their bias by turns, pole area and angle (no force):
    # the warning took force=None and raised a TypeError inside `ambctl design`. For a
    # bias, k_i = 4 p0/i0 and k_s = -4 p0/h0, so |k_s| h0 / k_i is the bias current
    # i0 = 1.0 A whatever p0 is (magnets.pair_coefficients)
    cfg = load(UFU, overrides=["weights.max_current_a=1.0"])
    text = current_warning(cfg)
    assert "1 A per air gap" in text, text
    assert f"at least {CURRENT_RATIO * 1.0:.3g} A" in text, text
    cfg = load(UFU, overrides=[f"weights.max_current_a={CURRENT_RATIO * 1.0}"])
    assert current_warning(cfg) == ""
