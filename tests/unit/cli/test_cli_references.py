"""How ``pbd status`` words the references a trajectory rests on and the other lost objects."""

from __future__ import annotations

import numpy as np

from shared.cli.references import other_lost_lines, state_lines
from shared.contract.messages import LostReference, ReferenceEntry, ReferenceState, SceneUpdate

UNIT = np.array([0.5, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0])


def test_each_state_says_what_the_robot_will_do_with_its_age() -> None:
    refs = (
        ReferenceState("cup", "lost", 97.7, 0.58, 3.56),
        ReferenceState("tray", "stale", 99.0, 3.58, 5.8),
        ReferenceState("mug", "lost", None, 1.0, 2.0),
        ReferenceState("lid", "demonstrated", None, 1.0, 2.0),
        ReferenceState("box", "current", None, 1.0, 2.0),
    )
    assert state_lines(refs, 100.0) == [
        "the trajectory rests on:",
        "  cup   lost 2.3 s ago: at its last seen pose; pbd robot execute refuses "
        "(samples 0.58-3.56 s)",
        "  tray  stale: a newer scene was refused 1.0 s ago; pbd robot execute refuses "
        "(samples 3.58-5.80 s)",
        "  mug   lost (never seen): at its last seen pose; pbd robot execute refuses "
        "(samples 1.00-2.00 s)",
        "  lid   demonstrated pose (no scene gave it) (samples 1.00-2.00 s)",
        "  box   current (samples 1.00-2.00 s)",
    ]
    assert state_lines((), 100.0) == []


def test_a_lost_obstacle_is_listed_apart_from_the_references_the_plan_rests_on() -> None:
    box = ReferenceEntry("box", UNIT, 0.07)
    scene = SceneUpdate(
        (ReferenceEntry("cup", UNIT, 0.045),),
        90.0,
        3,
        obstacles=(box,),
        lost=(LostReference("cup", 95.0), LostReference("box", 96.5)),
    )
    rested = (ReferenceState("cup", "lost", 95.0, 0.5, 3.5),)
    assert other_lost_lines(scene, rested, 100.0) == [
        "lost, but nothing rests on it:",
        "  box  lost 3.5 s ago: an obstacle, kept clear of at its last seen pose",
    ]
    assert other_lost_lines(None, rested, 100.0) == []
    assert other_lost_lines(SceneUpdate((), 1.0, 1), (), 100.0) == []
