"""The annotation web tool: a Flask application over one annotation dataset folder.

:func:`create_app` builds the application; :func:`make_server` serves it (threaded, on
``127.0.0.1`` by default) and :func:`serve` runs it until interrupted. The page
(``annotate/web/``: ``index.html``, ``app.js``, ``app.css``) talks to the JSON API below;
the API is documented in ``docs/annotation.md``.

Safe as a shared tool:

- no path of a request reaches the file system: images are found by scene id and kind
  in the scene table (whose paths are checked to stay inside the folder), the page's
  files by name in a fixed list; anything else is 404;
- every body is JSON of at most :data:`MAX_REQUEST_BYTES`, every field checked for type,
  length and range; a bad request is a 4xx with ``{"error": reason}``;
- descriptions are saved through :class:`annotate.descriptions.AnnotationDataset`
  (atomic rewrite of the annotator's file under a lock per annotator): concurrent
  annotators lose nothing, and a restart resumes each one at the first scene they have
  not reviewed.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import threading
from collections.abc import Collection, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from annotate.dataset import DatasetError, Example, dumps_jsonl
from annotate.dataset_v2 import MAX_TIME_CHARS, Status
from annotate.descriptions import ANNOTATOR_PREFIX, AnnotationDataset, is_annotator_name
from annotate.descriptions_lf import (
    MAX_LF_CHARS,
    MAX_SENTENCE_CHARS,
    LFCheckError,
    check_lf,
    propose,
)
from annotate.errors import AnnotateError
from annotate.extract_table import IMAGE_KINDS, Scene, is_scene_id

__all__ = [
    "DEFAULT_HOST",
    "DEFAULT_PORT",
    "MAX_REQUEST_BYTES",
    "ServerError",
    "create_app",
    "make_server",
    "serve",
]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
MAX_REQUEST_BYTES = 64 * 1024
"""The largest request body accepted (bytes)."""

_PAGE_FILES = {"index.html": "text/html", "app.js": "text/javascript",
               "app.css": "text/css"}
_LOOPBACK = ("127.0.0.1", "localhost", "::1")
_SAVE_FIELDS = {"annotator", "scene_id", "sentence", "lf", "grounding", "status", "time",
                "proposal_lf", "proposal_grounding", "id"}


class ServerError(AnnotateError):
    """The tool cannot start (e.g. the dataset folder is not an annotation dataset)."""


class _BadRequest(Exception):
    def __init__(self, reason: str, status: int = 400) -> None:
        super().__init__(reason)
        self.reason = reason
        self.status = status


def _now() -> str:
    """The request's time (the server's clock: the tool is not the pipeline)."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")


# ---------------------------------------------------------------------- checks
def _body(request: Any, allowed: set[str]) -> dict[str, Any]:
    if not request.is_json:
        raise _BadRequest("the body must be JSON (Content-Type: application/json)", 415)
    try:
        data = json.loads(request.get_data(cache=False))  # at most MAX_REQUEST_BYTES
    except (ValueError, RecursionError) as err:
        reason = "nested too deeply" if isinstance(err, RecursionError) else "not valid JSON"
        raise _BadRequest(f"the body is {reason}") from err
    if not isinstance(data, dict):
        raise _BadRequest("the body must be a JSON object")
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise _BadRequest(f"unknown field(s) {unknown} (allowed: {sorted(allowed)})")
    return data


def _text(data: Mapping[str, Any], name: str, limit: int, *, required: bool = True,
          empty: bool = False) -> str | None:
    value = data.get(name)
    if value is None:
        if required:
            raise _BadRequest(f"missing field {name!r}")
        return None
    if not isinstance(value, str):
        raise _BadRequest(f"field {name!r} must be a string, got {type(value).__name__}")
    if len(value) > limit:
        raise _BadRequest(f"field {name!r} has {len(value)} characters; at most {limit}")
    if not empty and not value.strip():
        raise _BadRequest(f"field {name!r} is empty")
    return value


def _ids(data: Mapping[str, Any], name: str, scene: Scene, *,
         required: bool = True) -> tuple[int, ...] | None:
    value = data.get(name)
    if value is None:
        if required:
            raise _BadRequest(f"missing field {name!r}")
        return None
    known = set(scene.kb.ids)
    if not isinstance(value, list) or len(value) > len(known) or not all(
            isinstance(v, int) and not isinstance(v, bool) for v in value):
        raise _BadRequest(f"field {name!r} must be a list of at most {len(known)} object ids")
    missing = sorted(set(value) - known)
    if missing:
        raise _BadRequest(f"field {name!r} names object(s) {missing} that scene {scene.id} "
                          f"lacks (ids {sorted(known)})")
    return tuple(sorted(set(value)))


def _annotator(value: Any) -> str:
    if not is_annotator_name(value):
        raise _BadRequest("annotator must be 1 to 32 letters, digits, '_' or '-', starting "
                          f"with a letter or digit, got {value!r}"[:300])
    return str(value)


# ---------------------------------------------------------------------- views
def _scene_json(ds: AnnotationDataset, scene: Scene, annotator: str | None) -> dict[str, Any]:
    kb = scene.kb
    objects = []
    for o in kb.objects:
        objects.append({"id": o.id, "name": o.name, "categories": list(o.categories),
                        "position": list(o.position) if o.position is not None else None,
                        "size": list(o.size) if o.size is not None else None,
                        "relations": _relations(kb, o.id)})
    mine: list[dict[str, Any]] = []
    others: list[str] = []
    for ex in ds.descriptions():
        if ex.scene_id != scene.id:
            continue
        if annotator is not None and ex.annotator == ANNOTATOR_PREFIX + annotator:
            mine.append(ex.to_json_dict())
        elif ex.sentence not in others:
            others.append(ex.sentence)
    return {"id": scene.id, "recording": scene.recording, "stamp_ns": scene.stamp_ns,
            "kb_source": scene.kb_source, "ground_truth": scene.ground_truth is not None,
            "objects": objects,
            "images": [{"kind": i.kind, "url": f"/images/{scene.id}/{i.kind}",
                        "width": i.width, "height": i.height,
                        "boxes": [b.to_json_dict() for b in i.boxes]} for i in scene.images],
            "descriptions": mine, "others": others}


def _relations(kb: Any, oid: int) -> dict[str, list[int]]:
    from pipeline.kb import Relation

    out: dict[str, list[int]] = {}
    for r in Relation:
        ys = sorted(b for a, b in kb.pairs(r) if a == oid)
        if ys:
            out[r.value] = ys
    return out


def create_app(folder: str | Path, parser: Any = None,
               allowed_hosts: Collection[str] | None = None) -> Any:
    """The Flask application of the annotation dataset in ``folder``; ``parser`` a
    :class:`pipeline.language.SemanticParser` (default: the seed lexicon's).

    ``allowed_hosts`` (``host:port`` texts), when given, are the only ``Host`` headers
    answered (400 otherwise): a page of another site whose name an attacker points at
    127.0.0.1 (DNS rebinding) cannot then read or write through the annotator's browser.
    """
    from flask import Flask, Response, jsonify, request, send_file
    from werkzeug.exceptions import HTTPException

    from pipeline.language import SemanticParser

    try:
        ds = AnnotationDataset(folder)
    except DatasetError as err:
        raise ServerError(str(err)) from err
    parser = parser or SemanticParser.default()
    parse_lock = threading.Lock()
    app = Flask("annotate.server", static_folder=None)
    app.config["MAX_CONTENT_LENGTH"] = MAX_REQUEST_BYTES
    app.config["JSON_SORT_KEYS"] = False

    @app.before_request
    def check_host() -> None:
        if allowed_hosts is not None and request.host not in allowed_hosts:
            raise _BadRequest(f"host {request.host[:80]!r} is not this tool's (use "
                              f"{sorted(allowed_hosts)[0]})")

    def scene_of(scene_id: Any) -> Scene:
        scene = ds.scene(scene_id) if is_scene_id(scene_id) else None
        if scene is None:
            raise _BadRequest(f"no scene {str(scene_id)[:140]!r} in this dataset", 404)
        return scene

    @app.errorhandler(_BadRequest)
    def bad_request(err: _BadRequest) -> Any:
        return jsonify(error=err.reason), err.status

    @app.errorhandler(HTTPException)
    def http_error(err: HTTPException) -> Any:
        reasons = {413: f"the request is larger than {MAX_REQUEST_BYTES} bytes"}
        return jsonify(error=reasons.get(err.code or 0, err.description)), err.code

    @app.get("/")
    def index() -> Any:
        return page("index.html")

    @app.get("/static/<name>")
    def page(name: str) -> Any:
        if name not in _PAGE_FILES:
            raise _BadRequest(f"no page file {name[:80]!r}", 404)
        data = (resources.files("annotate") / "web" / name).read_bytes()
        return Response(data, mimetype=_PAGE_FILES[name])

    @app.get("/images/<scene_id>/<kind>")
    def image(scene_id: str, kind: str) -> Any:
        scene = scene_of(scene_id)
        entry = scene.image(kind) if kind in IMAGE_KINDS else None
        if entry is None:
            raise _BadRequest(f"scene {scene.id} has no image {kind[:20]!r}", 404)
        path = (ds.folder / entry.path).resolve()
        if not path.is_relative_to(ds.folder) or not path.is_file():
            raise _BadRequest(f"the image of scene {scene.id} is missing", 404)
        return send_file(path, mimetype="image/jpeg", max_age=3600)

    @app.get("/api/scenes")
    def scenes() -> Any:
        return jsonify(scenes=[{"id": s.id, "recording": s.recording,
                                "objects": len(s.kb.objects)} for s in ds.scenes],
                       annotators=ds.annotators())

    @app.get("/api/scenes/<scene_id>")
    def scene(scene_id: str) -> Any:
        name = request.args.get("annotator")
        return jsonify(_scene_json(ds, scene_of(scene_id),
                                   _annotator(name) if name is not None else None))

    @app.get("/api/annotators")
    def everyone() -> Any:
        rows = [ds.progress(n) for n in ds.annotators()]
        return jsonify(annotators=[{"annotator": p.annotator, "done": p.done,
                                    "total": p.total, "descriptions": p.descriptions}
                                   for p in rows])

    @app.get("/api/annotators/<name>")
    def progress(name: str) -> Any:
        p = ds.progress(_annotator(name))
        return jsonify(annotator=p.annotator, done=p.done, total=p.total,
                       descriptions=p.descriptions, next_scene=p.next_scene)

    @app.post("/api/propose")
    def propose_view() -> Any:
        data = _body(request, {"scene_id", "sentence"})
        s = scene_of(data.get("scene_id"))
        sentence = _text(data, "sentence", MAX_SENTENCE_CHARS) or ""
        with parse_lock:
            proposal = propose(parser, sentence, s.kb)
        return jsonify(proposal.to_json_dict())

    @app.post("/api/check")
    def check_view() -> Any:
        data = _body(request, {"scene_id", "lf"})
        s = scene_of(data.get("scene_id"))
        text = _text(data, "lf", MAX_LF_CHARS) or ""
        try:
            return jsonify(check_lf(text, s.kb).to_json_dict())
        except LFCheckError as err:
            raise _BadRequest(f"logical form: {err}", 422) from err

    @app.post("/api/descriptions")
    def save_view() -> Any:
        data = _body(request, _SAVE_FIELDS)
        return jsonify(description=_save(ds, data, scene_of)), 201

    @app.get("/api/export")
    def export() -> Any:
        fmt = request.args.get("format", "jsonl")
        if fmt not in ("jsonl", "parquet"):
            raise _BadRequest(f"format must be jsonl or parquet, got {fmt[:20]!r}")
        items = ds.examples(confirmed_only=request.args.get("all") != "1")
        if fmt == "jsonl":
            body = dumps_jsonl(items).encode("utf-8")
            mimetype = "application/x-ndjson"
        else:
            from annotate.dataset_parquet import to_frame

            buf = io.BytesIO()
            version = "kejia.weg/2" if any(e.format == "kejia.weg/2" for e in items) \
                else "kejia.weg/1"
            to_frame(items).write_parquet(buf, metadata={"format": version})
            body, mimetype = buf.getvalue(), "application/vnd.apache.parquet"
        return Response(body, mimetype=mimetype, headers={
            "Content-Disposition": f"attachment; filename=descriptions.{fmt}"})

    return app


def _save(ds: AnnotationDataset, data: Mapping[str, Any], scene_of: Any) -> dict[str, Any]:
    name = _annotator(data.get("annotator"))
    s = scene_of(data.get("scene_id"))
    sentence = _text(data, "sentence", MAX_SENTENCE_CHARS) or ""
    try:
        status = Status(data.get("status", "confirmed"))
    except ValueError as err:
        raise _BadRequest(f"field 'status' must be one of {[x.value for x in Status]}, "
                          f"got {str(data.get('status'))[:40]!r}") from err
    lf = _text(data, "lf", MAX_LF_CHARS, required=status is not Status.REJECTED, empty=True)
    grounding = _ids(data, "grounding", s, required=status is not Status.REJECTED) or ()
    lf_text = ""
    if lf and lf.strip():
        try:
            lf_text = check_lf(lf, s.kb).lf
        except LFCheckError as err:
            raise _BadRequest(f"logical form: {err}", 422) from err
    elif status is not Status.REJECTED:
        raise _BadRequest("field 'lf' is empty (only a rejected description may have none)")
    proposal_lf = _text(data, "proposal_lf", MAX_LF_CHARS, required=False)
    if proposal_lf is not None:
        try:
            proposal_lf = check_lf(proposal_lf, s.kb).lf
        except LFCheckError:
            proposal_lf = None  # a proposal the check refuses is not kept as one
    time = _text(data, "time", MAX_TIME_CHARS, required=False) or _now()
    desc_id = _text(data, "id", 200, required=False)
    if desc_id is not None and not desc_id.startswith(f"{s.id}.{name}."):
        raise _BadRequest(f"description id {desc_id[:80]!r} is not one of {name}'s on "
                          f"scene {s.id}", 403)
    try:
        saved = ds.save(Example(
            id=desc_id or "", scene_id=s.id, sentence=sentence, lf=lf_text,
            grounding=grounding, annotator=ANNOTATOR_PREFIX + name, status=status,
            time=time, proposal_lf=proposal_lf,
            proposal_grounding=_ids(data, "proposal_grounding", s, required=False)))
    except DatasetError as err:
        raise _BadRequest(str(err), 422) from err
    return saved.to_json_dict()


def make_server(folder: str | Path, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                parser: Any = None) -> Any:
    """A threaded WSGI server of the tool (``port`` 0: any free port; the server's
    ``server_port`` says which). Call ``serve_forever()`` / ``shutdown()``."""
    from werkzeug.serving import make_server as _make

    hosts: set[str] = set()
    app = create_app(folder, parser, hosts if host in _LOOPBACK else None)
    try:
        server = _make(host, port, app, threaded=True)
    except OSError as err:
        raise ServerError(f"cannot listen on {host}:{port}: {err.strerror or err}") from err
    # on loopback only this machine's names for it are answered (the port known now)
    hosts.update(f"{name}:{server.server_port}" for name in ("127.0.0.1", "localhost",
                                                              "[::1]"))
    return server


def serve(folder: str | Path, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
          parser: Any = None, announce: Any = print) -> None:
    """Serve the tool until interrupted (Ctrl-C)."""
    server = make_server(folder, host, port, parser)
    announce(f"annotating {Path(folder)} at http://{host}:{server.server_port}/ (Ctrl-C stops)")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
