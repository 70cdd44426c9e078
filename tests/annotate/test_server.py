"""The annotation web tool's API: validation, traversal, concurrency, resumption."""

from __future__ import annotations

import contextlib
import http.client
import json
import shutil
import threading
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from annotate.dataset import read_jsonl
from annotate.descriptions import AnnotationDataset
from annotate.server import MAX_REQUEST_BYTES, ServerError, create_app, make_server

LF = "lambda x. exists y. drink(x) & left_rel(x, y) & food(y)"


@contextlib.contextmanager
def _running(folder: Path) -> Iterator[tuple[str, int, Path]]:
    srv = make_server(folder, "127.0.0.1", 0)
    thread = threading.Thread(target=srv.serve_forever, kwargs={"poll_interval": 0.02},
                              daemon=True)
    thread.start()
    try:
        yield "127.0.0.1", srv.server_port, folder
    finally:
        srv.shutdown()
        srv.server_close()
        thread.join(5)


@pytest.fixture
def server(table1_ds: Path) -> Iterator[tuple[str, int, Path]]:
    """A server of a private copy of the dataset (tests that save)."""
    with _running(table1_ds) as addr:
        yield addr


@pytest.fixture(scope="module")
def reader(table1_ds_master: Path, tmp_path_factory: pytest.TempPathFactory
           ) -> Iterator[tuple[str, int, Path]]:
    """One server for the tests whose requests are all refused or read only."""
    folder = Path(shutil.copytree(table1_ds_master, tmp_path_factory.mktemp("ro") / "ds"))
    with _running(folder) as addr:
        yield addr


def _request(addr: tuple[str, int, Path], method: str, path: str, body: Any = None,
             content_type: str = "application/json") -> tuple[int, Any]:
    conn = http.client.HTTPConnection(addr[0], addr[1], timeout=30)
    try:
        data = body if isinstance(body, bytes) or body is None else json.dumps(body).encode()
        headers = {"Content-Type": content_type} if data is not None else {}
        conn.request(method, path, body=data, headers=headers)  # the path goes out raw
        resp = conn.getresponse()
        raw = resp.read()
        try:
            return resp.status, json.loads(raw)
        except ValueError:
            return resp.status, raw
    finally:
        conn.close()


def _save(annotator: str, scene: str = "table1-0000", **kw: Any) -> dict[str, Any]:
    return {"annotator": annotator, "scene_id": scene, "sentence": "the drink left of a food",
            "lf": LF, "grounding": [1, 6], "status": "confirmed",
            "time": "2026-12-16T09:00:00Z", **kw}


@pytest.mark.parametrize("path", [
    "/../../etc/passwd", "/static/../../etc/passwd", "/static/..%2F..%2Fetc%2Fpasswd",
    "/static/%2e%2e%2f%2e%2e%2fetc%2fpasswd", "/static/%252e%252e%252fetc%252fpasswd",
    "/images/..%2F..%2Fetc%2Fpasswd/1394", "/images/table1-0000/..%2F..%2Fetc%2Fpasswd",
    "/images/table1-0000/%2e%2e", "/images/%2e%2e/1394", "/images/table1-0000/../../scenes.parquet",
    "/static/..\\..\\etc\\passwd", "/api/scenes/..%2F..%2Fetc%2Fpasswd",
    "/api/annotators/..%2F..%2Fetc%2Fpasswd", "/static/index.html%00.png",
    "/scenes.parquet", "/descriptions/al.jsonl",
])
def test_no_path_outside_reaches_the_disk(reader: tuple[str, int, Path], path: str) -> None:
    status, body = _request(reader, "GET", path)
    assert 400 <= status < 500, (path, status)
    assert b"root:" not in (body if isinstance(body, bytes) else json.dumps(body).encode())
    if isinstance(body, dict):
        assert body["error"]


def test_pages_images_and_the_api(reader: tuple[str, int, Path]) -> None:
    server = reader
    status, page = _request(server, "GET", "/")
    assert status == 200 and b"kejia annotate" in page
    assert _request(server, "GET", "/static/app.js")[0] == 200
    status, img = _request(server, "GET", "/images/table1-0000/1394")
    assert status == 200 and img[:2] == b"\xff\xd8"
    status, scene = _request(server, "GET", "/api/scenes/table1-0000?annotator=al")
    assert status == 200 and len(scene["objects"]) == 8 and scene["images"][0]["boxes"]
    status, p = _request(server, "POST", "/api/propose",
                         {"scene_id": "table1-0000", "sentence": "the drink to the left of a food"})
    assert status == 200 and p["lf"] == LF and p["grounding"] == [1, 6]
    status, c = _request(server, "POST", "/api/check", {"scene_id": "table1-0000",
                                                       "lf": "lambda x. ice_tea(x)"})
    assert status == 200 and c["grounding"] == [2]


@pytest.mark.parametrize(("method", "path", "body", "ctype", "code", "reason"), [
    ("POST", "/api/descriptions", b"{", "application/json", 400, "not valid JSON"),
    ("POST", "/api/descriptions", b"\xff\xfe", "application/json", 400, "not valid JSON"),
    ("POST", "/api/descriptions", b"[" * 30000 + b"]" * 30000, "application/json", 400,
     "nested too deeply"),
    ("POST", "/api/descriptions", b"[]", "application/json", 400, "JSON object"),
    ("POST", "/api/descriptions", b"a=b", "application/x-www-form-urlencoded", 415, "JSON"),
    ("POST", "/api/descriptions", b"x" * (MAX_REQUEST_BYTES + 1), "application/json", 413,
     "larger than"),
    ("POST", "/api/descriptions", _save("al", colour="red"), None, 400, "unknown field"),
    ("POST", "/api/descriptions", _save("../etc"), None, 400, "annotator must be"),
    ("POST", "/api/descriptions", _save("al", scene="nope"), None, 404, "no scene"),
    ("POST", "/api/descriptions", _save("al", grounding=[99]), None, 400, "lacks"),
    ("POST", "/api/descriptions", _save("al", grounding="1"), None, 400, "list of at most"),
    ("POST", "/api/descriptions", _save("al", lf="lambda x. drink(x"), None, 422,
     "not a logical form"),
    ("POST", "/api/descriptions", _save("al", status="maybe"), None, 400, "status"),
    ("POST", "/api/descriptions", _save("al", sentence="x" * 501), None, 400, "at most 500"),
    ("POST", "/api/descriptions", _save("al", time="noon"), None, 422, "ISO 8601"),
    ("POST", "/api/descriptions", _save("al", id="table1-0000.bo.1"), None, 403, "not one of"),
    ("POST", "/api/descriptions", _save("al", sentence=7), None, 400, "must be a string"),
    ("POST", "/api/check", {"scene_id": "table1-0000", "lf": 'drink("amsa")'}, None, 422,
     "type <e,t>"),
    ("GET", "/api/export?format=xml", None, None, 400, "jsonl or parquet"),
    ("DELETE", "/api/descriptions", None, None, 405, ""),
])
def test_malformed_requests_get_4xx_with_a_reason(
        reader: tuple[str, int, Path], method: str, path: str, body: Any, ctype: str | None,
        code: int, reason: str) -> None:
    status, answer = _request(reader, method, path, body, ctype or "application/json")
    assert status == code, answer
    assert isinstance(answer, dict) and reason in answer["error"]
    assert not (reader[2] / "descriptions").exists()  # nothing refused was saved


def test_concurrent_annotators_lose_nothing_and_a_restart_resumes(
        server: tuple[str, int, Path]) -> None:
    names = ["al", "bo", "cy", "al"]  # al twice: two tabs of one annotator at once
    per_thread = 8

    def work(i: int) -> list[int]:
        codes = []
        for k in range(per_thread):
            scene = "table1-0000" if k % 2 == 0 else "table1-0001"
            body = _save(names[i], scene, sentence=f"thread {i} item {k}")
            codes.append(_request(server, "POST", "/api/descriptions", body)[0])
        return codes

    with ThreadPoolExecutor(len(names)) as pool:
        codes = [c for cs in pool.map(work, range(len(names))) for c in cs]
    assert codes == [201] * (len(names) * per_thread)
    folder = server[2]
    for name in ("al", "bo", "cy"):
        items = read_jsonl(folder / "descriptions" / f"{name}.jsonl")
        want = per_thread * names.count(name)
        assert len(items) == want and len({e.id for e in items}) == want
    al = {e.sentence for e in read_jsonl(folder / "descriptions" / "al.jsonl")}
    assert al == {f"thread {i} item {k}" for i in (0, 3) for k in range(per_thread)}
    # a restarted tool resumes each annotator at the first scene they have not done
    status, prog = _request(server, "GET", "/api/annotators/al")
    assert status == 200 and prog["next_scene"] == "table1-0002" and prog["done"] == 2
    client = create_app(folder).test_client()
    assert client.get("/api/annotators/al").get_json()["next_scene"] == "table1-0002"
    assert client.get("/api/annotators/dee").get_json()["next_scene"] == "table1-0000"
    export = client.get("/api/export?format=parquet")
    assert export.status_code == 200 and export.data[:4] == b"PAR1"
    assert len(AnnotationDataset(folder).examples()) == len(names) * per_thread


def test_not_a_dataset(tmp_path: Path) -> None:
    with pytest.raises(ServerError, match="scene table"):
        create_app(tmp_path)


def test_only_this_machines_host_names_on_loopback(reader: tuple[str, int, Path]) -> None:
    server = reader
    conn = http.client.HTTPConnection(server[0], server[1], timeout=30)
    try:
        conn.request("GET", "/api/scenes", headers={"Host": f"evil.example:{server[1]}"})
        resp = conn.getresponse()
        assert resp.status == 400 and "is not this tool's" in json.loads(resp.read())["error"]
    finally:
        conn.close()
    status, team = _request(server, "GET", "/api/annotators")
    assert status == 200 and team == {"annotators": []}
