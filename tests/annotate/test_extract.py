"""Scene snapshots from the sample recording (annotate.extract, annotate.extract_table)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from annotate.extract import (
    ExtractConfig,
    ExtractError,
    extract_scenes,
    parse_duration,
    project_boxes,
)
from annotate.extract_table import SCENES_FILE, read_scenes
from pipeline.kb import KnowledgeBase
from pipeline.perception.frame import PinholeCamera
from tests.conftest import RECORDINGS


def test_snapshots_of_the_sample(table1_ds_master: Path, table1_kb: KnowledgeBase) -> None:
    scenes = read_scenes(table1_ds_master)
    assert [s.id for s in scenes] == ["table1-0000", "table1-0001", "table1-0002"]
    stamps = [s.stamp_ns for s in scenes]
    assert all(b - a >= 2_000_000_000 for a, b in itertools.pairwise(stamps))
    for s in scenes:
        assert s.kb_source == "ground-truth" and s.recording == "table1.mcap"
        assert s.ground_truth is not None
        # the simulated scene is the paper's Table 1: same objects, same relations
        assert sorted(o.name for o in s.kb.objects) == sorted(o.name for o in table1_kb.objects)
        assert s.kb.relations == table1_kb.relations
        assert [i.kind for i in s.images] == ["1394", "kinect"]
        for im in s.images:
            assert (table1_ds_master / im.path).read_bytes()[:2] == b"\xff\xd8"  # JPEG
            assert {b.id for b in im.boxes} == set(s.kb.ids)
            for b in im.boxes:
                assert 0 <= b.x0 < b.x1 <= im.width and 0 <= b.y0 < b.y1 <= im.height
        assert {b.source for b in s.image("kinect").boxes} == {"mask"}
        assert {b.source for b in s.image("1394").boxes} == {"projection"}
        assert (s.image("1394").width, s.image("1394").height) == (1280, 960)


def test_refuses_a_non_empty_folder_and_keeps_descriptions(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    (out / "descriptions").mkdir(parents=True)
    (out / "descriptions" / "al.jsonl").write_text("")
    with pytest.raises(ExtractError, match="not empty"):
        extract_scenes([RECORDINGS / "table1.mcap"], out)
    assert not (out / SCENES_FILE).exists()
    with pytest.raises(ExtractError, match=r"missing\.mcap: cannot open"):
        extract_scenes([tmp_path / "missing.mcap"], tmp_path / "other")


def test_config_and_durations() -> None:
    assert parse_duration("5s") == 5.0
    assert parse_duration("500ms") == 0.5
    assert parse_duration("2.5") == 2.5
    assert parse_duration("1m") == 60.0
    for bad in ("", "-1s", "0", "5 parsecs", "s"):
        with pytest.raises(ExtractError):
            parse_duration(bad)
    with pytest.raises(ExtractError, match="KB source"):
        ExtractConfig(kb_source="oracle")
    with pytest.raises(ExtractError, match="jpeg_quality"):
        ExtractConfig(jpeg_quality=0)


def test_projected_boxes() -> None:
    kb = KnowledgeBase.from_json_dict({"format": "kejia.kb/1", "objects": [
        {"id": 1, "name": "a", "position": [1.0, 0.0, 0.0], "size": [0.1, 0.2, 0.2]},
        {"id": 2, "name": "behind the camera", "position": [-1.0, 0.0, 0.0],
         "size": [0.1, 0.1, 0.1]},
        {"id": 3, "name": "no geometry"}]})
    camera = PinholeCamera.from_k((100.0, 0, 50, 0, 100.0, 50, 0, 0, 1), 100, 100)
    # optical axis (z) along base x, image x along -y, image y along -z
    pose = np.eye(4)
    pose[:3, :3] = np.array([[0, 0, 1], [-1, 0, 0], [0, -1, 0]], dtype=float)
    boxes = project_boxes(kb, camera, pose)
    assert [b.id for b in boxes] == [1]
    b = boxes[0]
    # 0.2 m wide at 0.95..1.05 m: about 19..21 px wide around the centre (50, 50)
    assert b.x0 < 50 < b.x1 and b.y0 < 50 < b.y1
    assert 19 <= b.x1 - b.x0 <= 23 and 19 <= b.y1 - b.y0 <= 23
    assert project_boxes(kb, camera, None) == ()


def test_an_extraction_over_another_removes_the_images_no_scene_names(
        tmp_path: Path, table1_kb: KnowledgeBase) -> None:
    from annotate.extract import _remove_stale_images
    from annotate.extract_table import Scene, SceneImage

    images = tmp_path / "images"
    images.mkdir()
    for name in ("a_kinect.jpg", "old_kinect.jpg"):
        (images / name).write_bytes(b"\xff\xd8")
    scene = Scene("a", "r.mcap", 0, 0, "ground-truth", table1_kb, None,
                  (SceneImage("kinect", "images/a_kinect.jpg", 640, 480),))
    _remove_stale_images(tmp_path, [scene])
    assert sorted(p.name for p in images.iterdir()) == ["a_kinect.jpg"]
