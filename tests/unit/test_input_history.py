"""InputHistory: the pieces of constant input over an interval, as the observers integrate them."""

from autopilot.core.control.input_history import InputHistory


def test_pieces_cover_the_interval_with_the_input_in_force():
    h = InputHistory(depth=4)
    assert h.segments(0.0, 1.0) == [(0.0, 1.0, 0.0)]  # nothing recorded: the initial input
    for k in range(6):
        h.record(k * 0.02, float(k))  # kept: 2 @ 0.04, 3 @ 0.06, 4 @ 0.08, 5 @ 0.10
    assert h.segments(0.03, 0.09) == [(0.03, 0.04, 2.0), (0.04, 0.06, 2.0), (0.06, 0.08, 3.0), (0.08, 0.09, 4.0)]
    assert h.segments(0.1, 0.2) == [(0.1, 0.2, 5.0)]  # after the last record: it still acts
    assert h.segments(0.05, 0.05) == []


def test_a_clock_that_stands_still_replaces_the_last_input():
    h = InputHistory()
    h.record(1.0, 3.0)
    h.record(1.0, 4.0)
    assert h.segments(1.0, 1.02) == [(1.0, 1.02, 4.0)]
