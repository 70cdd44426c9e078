"""The Foxglove layout shipped for ``kejia view --foxglove`` (``docs/foxglove/kejia.json``).

Built with ``foxglove-sdk``'s :mod:`foxglove.layouts` (layout format version 1): on the
left the 3D scene in ``base_link`` (the Kinect cloud coloured by depth, the laser scan, the
KB's boxes of ``/kb/scene``, the camera frames of ``/tf``) over the Kinect colour, Kinect
depth and 1394 images; on the right the robot's replies given now (``/dialogue/robot``),
tabs of the raw ``/parse``, ``/grounding``, ``/plan`` and ``/kb`` messages, and the
recorded dialogue with the replay's log (``foxglove.Log``).

Regenerate the file after a change with ``python -m replay.foxglove_layout
docs/foxglove/kejia.json`` (a test checks that it is up to date).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import foxglove.layouts as fl

from recorder.topics import (
    BASE_LINK,
    CAMERA1394_CALIBRATION,
    CAMERA1394_IMAGE,
    DIALOGUE_LOG,
    GROUNDING,
    KB,
    KINECT_CALIBRATION,
    KINECT_DEPTH,
    KINECT_RGB,
    LASER_SCAN,
    PARSE,
    PLAN,
)
from replay.foxglove_server import CLOUD_TOPIC
from replay.messages import KB_SCENE, REPLAY_LOG, ROBOT_REPLIES

__all__ = ["LAYOUT_FILE", "layout", "layout_json", "layout_topics"]

LAYOUT_FILE = Path("docs") / "foxglove" / "kejia.json"
"""Where the layout ships, relative to the repository."""


def _image(title: str, topic: str, calibration: str | None) -> fl.ImagePanel:
    return fl.ImagePanel(title=title, config=fl.ImageConfig(image_mode=fl.ImageModeConfig(
        image_topic=topic, calibration_topic=calibration)))


def _raw(title: str, topic: str) -> fl.RawMessagesPanel:
    return fl.RawMessagesPanel(title=title, config=fl.RawMessagesConfig(
        topic_path=topic, expansion="all"))


def layout() -> fl.Layout:
    """The layout (see the module docstring)."""
    scene = fl.ThreeDeePanel(title="scene (base_link)", config=fl.ThreeDeeConfig(
        follow_tf=BASE_LINK, fixed_frame=BASE_LINK, topics={
            CLOUD_TOPIC: fl.BaseRendererPointCloudTopicSettings(
                visible=True, point_size=2.0, color_mode="colormap", color_field="z",
                color_map="turbo"),
            LASER_SCAN: fl.BaseRendererLaserScanTopicSettings(
                visible=True, point_size=4.0, color_mode="flat", flat_color="#ff5050"),
            KB_SCENE: fl.BaseRendererSceneUpdateTopicSettings(visible=True,
                                                              show_outlines=True),
        }))
    images = fl.SplitContainer(direction="row", items=[
        fl.SplitItem(content=_image("Kinect RGB", KINECT_RGB, KINECT_CALIBRATION)),
        fl.SplitItem(content=_image("Kinect depth", KINECT_DEPTH, KINECT_CALIBRATION)),
        fl.SplitItem(content=_image("1394 camera", CAMERA1394_IMAGE, CAMERA1394_CALIBRATION)),
    ])
    stages = fl.TabContainer(tabs=[
        fl.TabItem(title="parse", content=_raw("parse", PARSE)),
        fl.TabItem(title="grounding", content=_raw("grounding", GROUNDING)),
        fl.TabItem(title="plan", content=_raw("plan", PLAN)),
        fl.TabItem(title="KB", content=_raw("KB", KB)),
    ])
    logs = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=fl.LogPanel(title="dialogue (recorded)", config=fl.LogConfig(
            topic_to_render=DIALOGUE_LOG, show_name=True))),
        fl.SplitItem(content=fl.LogPanel(title="replay log", config=fl.LogConfig(
            topic_to_render=REPLAY_LOG, show_name=True))),
    ])
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=1, content=_raw("robot replies (replay)", ROBOT_REPLIES)),
        fl.SplitItem(proportion=2, content=stages),
        fl.SplitItem(proportion=2, content=logs),
    ])
    left = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=3, content=scene), fl.SplitItem(proportion=2, content=images)])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=left), fl.SplitItem(proportion=2, content=right)]))


def layout_json() -> str:
    """The layout as the shipped file holds it (indented, keys sorted, final newline)."""
    return json.dumps(json.loads(layout().to_json()), indent=1, sort_keys=True) + "\n"


_TOPIC_KEYS = ("topicPath", "imageTopic", "calibrationTopic", "topicToRender")


def layout_topics() -> set[str]:
    """Every topic the layout shows (its panels' topics and the 3D panel's topic keys)."""
    return _topics(json.loads(layout().to_json()))


def _topics(node: object) -> set[str]:
    out: set[str] = set()
    if isinstance(node, dict):
        out |= {str(node[k]) for k in _TOPIC_KEYS if node.get(k)}
        if isinstance(node.get("topics"), dict):
            out |= set(node["topics"])
        for v in node.values():
            out |= _topics(v)
    elif isinstance(node, list):
        for v in node:
            out |= _topics(v)
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else LAYOUT_FILE
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(layout_json())
    print(f"wrote {target}")
