"""The shipped Foxglove layout is the generated one and shows only topics the server has."""

from __future__ import annotations

import json

from recorder.topics import TOPICS
from replay.foxglove_layout import LAYOUT_FILE, layout_json, layout_topics
from replay.foxglove_server import CLOUD_TOPIC
from replay.messages import DERIVED_TOPICS
from tests.conftest import REPO


def test_the_shipped_layout_is_up_to_date() -> None:
    shipped = (REPO / LAYOUT_FILE).read_text()
    assert shipped == layout_json(), "run: python -m replay.foxglove_layout"
    data = json.loads(shipped)
    assert data["version"] == 1 and data["content"]["type"] == "split"


def test_the_layout_shows_served_topics_images_cloud_boxes_and_dialogue() -> None:
    topics = layout_topics()
    served = set(TOPICS) | set(DERIVED_TOPICS) | {CLOUD_TOPIC}
    assert topics <= served, topics - served
    for needed in ("/kinect/rgb", "/kinect/depth", "/camera1394/image", CLOUD_TOPIC,
                   "/kb/scene", "/laser/scan", "/dialogue/robot", "/dialogue/log", "/parse",
                   "/grounding", "/plan", "/kb"):
        assert needed in topics, needed
