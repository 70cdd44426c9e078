"""The player: time window, topic filter, step and seek, pacing that never changes outputs."""

from __future__ import annotations

import pytest

from recorder import topics
from replay.player import Player, PlayerError, Window
from replay.reader import open_recording
from tests.conftest import RECORDINGS

SAMPLE = RECORDINGS / "table1.mcap"
S = 1_000_000_000


def test_window_and_topics_select_messages_by_log_time() -> None:
    with open_recording(SAMPLE) as rec:
        player = Player(rec, topics={topics.DIALOGUE}, window=Window(1.0, 3.0))
        msgs = list(player)
        start = player.start_ns
    assert start is not None
    assert msgs and all(m.topic == topics.DIALOGUE for m in msgs)
    assert all(start + S <= m.log_ns < start + 3 * S for m in msgs)
    assert [m.sample.text for m in msgs] == [  # type: ignore[union-attr]
        "There are eight objects on the table. Which one do you want?", "I want food",
        "Ok, there are two kinds of food on the table"]


def test_step_and_seek_forwards_and_backwards() -> None:
    with open_recording(SAMPLE) as rec:
        player = Player(rec, topics={topics.DIALOGUE})
        first = player.step()
        assert first is not None and player.start_ns is not None
        player.seek(3.0)
        later = player.step()
        assert later is not None and later.log_ns >= player.start_ns + 3 * S
        player.seek(0.0)
        again = player.step()
        assert again is not None and again.sort_key == first.sort_key
        rest = list(player)
    assert player.step() is None
    assert len(rest) == 5


def test_rate_paces_without_changing_the_messages() -> None:
    now = [0.0]
    slept: list[float] = []

    def sleep(d: float) -> None:
        slept.append(d)
        now[0] += d

    with open_recording(SAMPLE) as rec:
        fast = [m.sort_key for m in Player(rec, topics={topics.DIALOGUE})]
        paced = [m.sort_key for m in Player(rec, topics={topics.DIALOGUE}, rate=2.0,
                                            clock=lambda: now[0], sleep=sleep)]
    assert paced == fast
    # 6 turns from 0.3 s to 4.0 s of log time at 2x real time: 1.85 s of waiting
    assert sum(slept) == pytest.approx((4.0 - 0.3) / 2, abs=1e-6)


@pytest.mark.parametrize("window", [(-1.0, None), (2.0, 1.0)])
def test_bad_windows_are_refused(window: tuple[float, float | None]) -> None:
    with pytest.raises(PlayerError):
        Window(*window)


def test_bad_rate_is_refused() -> None:
    with open_recording(SAMPLE) as rec, pytest.raises(PlayerError, match="--rate"):
        Player(rec, rate=0)


def test_reading_ahead_on_a_thread_keeps_the_order_and_seeks() -> None:
    with open_recording(SAMPLE) as rec:
        few = {topics.DIALOGUE, topics.TF, topics.KINECT_CALIBRATION}
        plain = [m.sort_key for m in Player(rec, topics=few)]
        player = Player(rec, topics=few, read_ahead=4)
        ahead = [m.sort_key for m in player]
        player.seek(2.0)
        after = player.step()
        player.close()
    assert ahead == plain
    assert after is not None and after.sort_key == next(k for k in plain if k[0] >= after.log_ns)
