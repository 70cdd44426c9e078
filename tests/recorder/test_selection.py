"""recorder.selection: time bounds (relative seconds or absolute ns) and their checks."""

from __future__ import annotations

import pytest

from recorder.selection import Selection, SelectionError, TimeBound, parse_topics

T0 = 1_767_225_600_001_000_000


@pytest.mark.parametrize(("text", "ns", "absolute"), [
    ("2.5", 2_500_000_000, False),
    ("2.5s", 2_500_000_000, False),
    (" 0 ", 0, False),
    (".25", 250_000_000, False),
    ("1e-3", 1_000_000, False),
    ("0.000000001", 1, False),
    ("1767225600001000000ns", 1767225600001000000, True),
    ("1767225600001000000 ns", 1767225600001000000, True),
])
def test_time_bounds(text: str, ns: int, absolute: bool) -> None:
    bound = TimeBound.parse(text)
    assert (bound.ns, bound.absolute) == (ns, absolute)
    assert bound.resolve(T0) == (ns if absolute else T0 + ns)


@pytest.mark.parametrize(("text", "message"), [
    ("abc", "not a time: 'abc'"),
    ("", "not a time"),
    ("2.5 min", "not a time"),
    ("-1", "is negative"),
    ("1.5ns", "nanoseconds must be a whole number"),
])
def test_bad_time_bounds(text: str, message: str) -> None:
    with pytest.raises(SelectionError, match=message) as info:
        TimeBound.parse(text)
    if "not a time" in message:
        assert "seconds from the recording's start" in str(info.value)


def test_resolve_checks_the_window_against_the_recording() -> None:
    topics = ["/a", "/b"]
    last = T0 + 4_000_000_000
    sel = Selection(topics=frozenset({"/a"}), start=TimeBound.parse("1"),
                    end=TimeBound.parse(f"{T0 + 2_000_000_000}ns"))
    resolved = sel.resolve(topics, T0, last)
    assert (resolved.start_ns, resolved.end_ns) == (T0 + 1_000_000_000, T0 + 2_000_000_000)
    assert resolved.takes("/a") and not resolved.takes("/b")
    assert resolved.takes_time(T0 + 1_000_000_000) and not resolved.takes_time(
        T0 + 2_000_000_000)  # half-open
    assert Selection(end=TimeBound.parse("99")).resolve(topics, T0, last).end_ns == (
        T0 + 99_000_000_000)  # an end past the last message is fine
    with pytest.raises(SelectionError, match="has no messages"):
        Selection(start=TimeBound.parse("0")).resolve(topics, None, None)
    with pytest.raises(SelectionError, match=r"start 5 s is after the last message of x\.mcap"):
        Selection(start=TimeBound.parse("5")).resolve(topics, T0, last, where="x.mcap")
    with pytest.raises(SelectionError, match="not before end"):
        Selection(start=TimeBound.parse("2"), end=TimeBound.parse("2")).resolve(
            topics, T0, last)
    with pytest.raises(SelectionError, match="--topics: topic /c not in x.mcap "
                                             r"\(its topics: /a, /b\)"):
        Selection(topics=frozenset({"/c"})).resolve(topics, T0, last, where="x.mcap")


def test_a_selection_that_leaves_no_topic_is_refused() -> None:
    with pytest.raises(SelectionError, match=r"--exclude /a leaves no topic of x\.mcap"):
        Selection(topics=frozenset({"/a"}), exclude=frozenset({"/a"})).resolve(
            ["/a", "/b"], T0, T0, where="x.mcap")
    with pytest.raises(SelectionError, match="leaves no topic"):
        Selection(exclude=frozenset({"/a", "/b"})).resolve(["/a", "/b"], T0, T0)


def test_parse_topics() -> None:
    assert parse_topics(None) is None
    assert parse_topics(" , ") is None
    assert parse_topics("/a, /b,,/a") == frozenset({"/a", "/b"})
