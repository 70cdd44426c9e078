from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from kejia.cli import main
from tests.conftest import RECORDINGS
from tests.pipeline.perception._scenes import render


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(["perceive", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _rgbd(tmp_path: Path, depth_mm: np.ndarray, rgb: np.ndarray) -> list[str]:
    cv2.imwrite(str(tmp_path / "rgb.png"), rgb[:, :, ::-1])
    cv2.imwrite(str(tmp_path / "depth.png"), depth_mm)
    (tmp_path / "k.json").write_text(json.dumps({"fx": 525, "fy": 525, "cx": 319.5,
                                                 "cy": 239.5}))
    return ["--rgb", str(tmp_path / "rgb.png"), "--depth", str(tmp_path / "depth.png"),
            "--intrinsics", str(tmp_path / "k.json")]


def test_recording_geometry_only_json_and_labels(capsys, tmp_path: Path) -> None:
    labels = tmp_path / "labels.npy"
    code, out, _ = _run(capsys, str(RECORDINGS / "table1.mcap"), "--at", "0",
                        "--no-recognition", "--json", "--labels", str(labels))
    assert code == 0
    data = json.loads(out)
    assert data["format"] == "kejia.kb/1" and data["perception"]["frame"] == "base_link"
    ids = [o["id"] for o in data["objects"]]
    assert ids == list(range(1, 8))
    lab = np.load(labels)
    assert lab.shape == (480 * 640,) and set(np.unique(lab)) == {0, *ids}


def test_rgbd_files_table_output_and_png_labels(capsys, tmp_path: Path) -> None:
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10)),
                        ((0.8, 0.2, 0.80), (0.08, 0.08, 0.10))])
    args = _rgbd(tmp_path, (bundle.depth_m * 1000).astype(np.uint16), bundle.rgb)
    code, out, _ = _run(capsys, *args, "--no-recognition", "--labels",
                        str(tmp_path / "l.png"))
    assert code == 0, out
    assert "2 objects" in out and "derived from the table plane" in out
    assert "1   unknown" in out and "left" in out
    png = cv2.imread(str(tmp_path / "l.png"), cv2.IMREAD_UNCHANGED)
    assert png.shape == (480, 640) and png.dtype == np.uint16 and set(np.unique(png)) == {0, 1, 2}


def test_bad_inputs_are_clear_errors(capsys, tmp_path: Path) -> None:
    bundle, _ = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))])
    args = _rgbd(tmp_path, (bundle.depth_m * 1000).astype(np.uint16), bundle.rgb)
    # a wrong depth scale
    code, _, err = _run(capsys, *args, "--depth-scale", "1", "--no-recognition")
    assert code == 1 and "depth scale" in err and "Traceback" not in err
    # all-invalid depth
    cv2.imwrite(str(tmp_path / "zero.png"), np.zeros((480, 640), np.uint16))
    code, _, err = _run(capsys, *args[:2], "--depth", str(tmp_path / "zero.png"),
                        *args[4:], "--no-recognition")
    assert code == 1 and "no valid reading" in err
    # mismatched sizes
    cv2.imwrite(str(tmp_path / "small.png"), np.zeros((240, 320), np.uint16))
    code, _, err = _run(capsys, *args[:2], "--depth", str(tmp_path / "small.png"),
                        *args[4:])
    assert code == 1 and "do not match" in err
    # no calibration
    code, _, err = _run(capsys, *args[:4])
    assert code == 1 and "--intrinsics" in err
    # a cloud of NaNs
    pcd = tmp_path / "nan.pcd"
    pcd.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                   "WIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\nnan nan nan\nnan nan nan\n"
                   "nan nan nan\n")
    code, _, err = _run(capsys, "--cloud", str(pcd))
    assert code == 1 and "no valid point" in err
    # no input, two inputs
    code, _, err = _run(capsys)
    assert code == 1 and "give one input" in err


def test_unorganised_cloud_labels_in_input_order(capsys, tmp_path: Path) -> None:
    from pipeline.perception.geometry import back_project

    bundle, inst = render([((0.8, 0.0, 0.80), (0.08, 0.08, 0.10))])
    pts = back_project(bundle.depth_m, bundle.camera).reshape(-1, 3)
    keep = np.flatnonzero(np.isfinite(pts[:, 0]))[::3]
    pcd = tmp_path / "c.pcd"
    body = "\n".join(f"{x:.5f} {y:.5f} {z:.5f}" for x, y, z in pts[keep])
    pcd.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                   f"WIDTH {len(keep)}\nHEIGHT 1\nPOINTS {len(keep)}\nDATA ascii\n{body}\n")
    code, out, _ = _run(capsys, "--cloud", str(pcd), "--labels", str(tmp_path / "l.npy"))
    assert code == 0 and "1 object" in out
    lab = np.load(tmp_path / "l.npy")
    truth = inst.reshape(-1)[keep] == 1
    assert lab.shape == (len(keep),)
    assert ((lab == 1) == truth).mean() > 0.97
