"""Stepping pattern control (Eq. 11-13, Table 2)."""

from __future__ import annotations

import pytest

from pipeline.model.stepping import footsteps, stages

PAPER = ["LDS", "LSS", "RDS", "RSS", "LDS", "LSS", "RDS", "RSS", "LDS"]


def test_table_2_contact_sets_and_support_bounds():
    expected = {"LDS": ({"LH", "RT"}, "RT", "LH"), "LSS": ({"LH", "LT"}, "LH", "LT"),
                "RDS": ({"LT", "RH"}, "LT", "RH"), "RSS": ({"RH", "RT"}, "RH", "RT")}
    for st in stages(PAPER):
        contact, trailing, leading = expected[st.kind]
        assert set(st.contact) == contact
        assert (st.trailing, st.leading) == (trailing, leading)
        assert set(st.free) == {"LH", "LT", "RH", "RT"} - contact
        assert st.support == ("SS" if st.kind.endswith("SS") else "DS")


def test_no_slip_skips_only_the_redundant_toe_of_a_flat_foot():
    by_kind = {st.kind: st.no_slip for st in stages(PAPER)}
    assert by_kind["LSS"] == ("LH",) and by_kind["RSS"] == ("RH",)
    assert set(by_kind["LDS"]) == {"LH", "RT"} and set(by_kind["RDS"]) == {"LT", "RH"}


def test_footsteps_of_the_paper_pattern_alternate_along_the_path():
    steps = footsteps(stages(PAPER))
    assert [(s.foot, s.first, s.last) for s in steps] == [
        ("r", 0, 0), ("l", 0, 2), ("r", 2, 4), ("l", 4, 6), ("r", 6, 8), ("l", 8, 8)]
    assert [s.order for s in steps] == list(range(6))


@pytest.mark.parametrize("pattern", [["LSS", "RDS", "RSS", "LDS", "LSS"],
                                     ["RDS", "RSS", "LDS", "LSS", "RDS", "RSS", "LDS", "LSS", "RDS", "RSS",
                                      "LDS", "LSS", "RDS"]])
def test_footsteps_of_other_patterns_alternate_feet(pattern):
    steps = footsteps(stages(pattern))
    feet = [s.foot for s in steps]
    assert all(a != b for a, b in zip(feet, feet[1:], strict=False))
    for s in steps:
        for j in range(s.first, s.last + 1):
            assert any(p[0].lower() == s.foot for p in stages(pattern)[j].contact)


def test_with_toes_a_single_support_rolls_over_the_ball_and_the_trailing_foot_stands_on_its_forefoot():
    """The walk's pattern with ``roll``: each single support is a flat part (heel and ball down, support heel to
    ball) and a heel-off part (ball and tip down, support ball to tip), handing over at the ball; each double
    support has the trailing foot on ball and tip and the leading heel down, the heel-off part's support
    overlapping it from ball to tip; one no-slip row per foot down; every stage knows its pattern stage.  The
    control: without ``roll`` the stages are the paper's, one per stage type."""
    from pipeline.model.stepping import hands_over, stages

    pattern = ("LDS", "LSS", "RDS", "RSS", "LDS")
    rolled = stages(pattern, roll=True)
    assert [(s.kind, s.part) for s in rolled] == [("LDS", ""), ("LSS", "flat"), ("LSS", "heel-off"), ("RDS", ""),
                                                  ("RSS", "flat"), ("RSS", "heel-off"), ("LDS", "")]
    assert [s.pattern_index for s in rolled] == [0, 1, 1, 2, 3, 3, 4] and [s.index for s in rolled] == list(range(7))
    flat, off = rolled[1], rolled[2]
    assert (flat.contact, flat.trailing, flat.leading, flat.no_slip) == (("LH", "LB"), "LH", "LB", ("LH",))
    assert (off.contact, off.trailing, off.leading, off.no_slip) == (("LB", "LT"), "LB", "LT", ("LB",))
    assert set(off.free) == {"LH", "RH", "RB", "RT"}
    ds = rolled[6]
    assert (ds.trailing, ds.leading, set(ds.no_slip)) == ("RB", "LH", {"LH", "RB"})
    assert hands_over(rolled) == [True, True, False, True, True, False]
    plain = stages(pattern)
    assert [s.kind for s in plain] == list(pattern) and all(s.part == "" for s in plain)
    assert [s.pattern_index for s in plain] == list(range(5))
