"""Every sample type and message type round-trips: encode, write, read, decode, equal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from google.protobuf.message import Message
from hypothesis import given, settings
from hypothesis import strategies as st

from recorder import topics as T
from recorder.logformat import (
    DECODERS,
    ENCODERS,
    MESSAGE_CLASSES,
    CodecOptions,
    LogFormatError,
    decode,
    encode,
    parse_message,
)
from recorder.mcapfile import Compression
from recorder.proto.kejia import grounding_pb2, parse_pb2, plan_pb2
from recorder.samples import DialogueTurn, GroundTruth
from recorder.topics import ImageCodec
from recorder.writer import FixedLatency, Recorder, RecorderOptions

from . import synthetic as S
from .conftest import decode_all, read_messages
from .samples_eq import assert_same

NS = S.START_NS


def _samples() -> dict[str, tuple[str, object]]:
    rng = np.random.default_rng(7)
    return {
        "color": (T.KINECT_RGB, S.color(NS, rng)),
        "color1394": (T.CAMERA1394_IMAGE, S.color(NS, rng, 960, 1280, T.CAMERA1394_FRAME)),
        "depth": (T.KINECT_DEPTH, S.depth(NS, rng)),
        "calibration": (T.KINECT_CALIBRATION, S.calibration(NS)),
        "laser": (T.LASER_SCAN, S.laser(NS, rng)),
        "tf": (T.TF, S.transforms(NS)),
        "dialogue": (T.DIALOGUE, S.dialogue(NS, 0)),
        "ground_truth": (T.SIM_GROUND_TRUTH, S.ground_truth(NS, rng)),
    }


SAMPLES = _samples()
CODECS = [CodecOptions(), CodecOptions(rgb=ImageCodec.JPEG, depth=ImageCodec.PNG)]
APPROX = frozenset({"angle_increment"})


def _tolerance(kind: str, codecs: CodecOptions) -> float:
    return 3.0 if kind.startswith("color") and codecs.rgb is ImageCodec.JPEG else 0.0


def test_every_sample_type_has_an_encoder_and_its_schema_a_decoder() -> None:
    for spec in T.TOPICS.values():
        if spec.sample_type is None:
            continue
        assert spec.sample_type in ENCODERS, spec.name
        for codec in spec.codecs or (None,):
            assert spec.schema_for(codec) in DECODERS
    assert set(DECODERS) <= set(MESSAGE_CLASSES)


@pytest.mark.parametrize("codecs", CODECS, ids=["raw", "compressed"])
@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_encode_decode_in_memory(kind: str, codecs: CodecOptions) -> None:
    topic, sample = SAMPLES[kind]
    msg = encode(sample, codecs)
    spec = T.TOPICS[topic]
    assert msg.DESCRIPTOR.full_name == spec.schema_for(
        codecs.rgb if kind.startswith("color") else codecs.depth if kind == "depth" else None)
    again = parse_message(msg.DESCRIPTOR.full_name, msg.SerializeToString())
    meta = {"range_min": repr(0.02), "range_max": repr(30.0)}
    assert_same(sample, decode(again, meta), approx=APPROX,
                image_tolerance=_tolerance(kind, codecs))


@pytest.mark.parametrize("compression", list(Compression))
@pytest.mark.parametrize("codecs", CODECS, ids=["raw", "compressed"])
def test_every_sample_type_round_trips_through_a_file(tmp_path: Path, compression: Compression,
                                                      codecs: CodecOptions) -> None:
    path = tmp_path / f"{compression.value}.mcap"
    opts = RecorderOptions(compression=compression, codecs=codecs, clock=FixedLatency(5))
    with Recorder(path, options=opts) as rec:
        for kind in sorted(SAMPLES):
            topic, sample = SAMPLES[kind]
            rec.write(topic, sample)
    got = decode_all(path)
    by_topic = dict(got)
    for kind, (topic, sample) in SAMPLES.items():
        assert_same(sample, by_topic[topic], approx=APPROX,
                    image_tolerance=_tolerance(kind, codecs))
    # the dialogue mirror is written by default
    assert next(m for t, _s, m in read_messages(path) if t == T.DIALOGUE_LOG).message == (
        "user: I want the drink to the left of a food")


def _project_messages() -> list[tuple[str, Message]]:
    from recorder.logformat import to_timestamp

    plan = plan_pb2.Plan(timestamp=to_timestamp(NS), target=3)
    for i, (action, obj) in enumerate([("grasp", 6), ("putdown", 6), ("grasp", 3)]):
        plan.steps.add(action=action, object=obj, step=i)
    plan.statistics.satisfiable = True
    plan.statistics.horizon = 3
    plan.statistics.models = 1
    return [
        (T.PARSE, parse_pb2.Parse(timestamp=to_timestamp(NS), utterance="I want food",
                                  logical_form="(lambda $0 (food $0))", derivation="NP",
                                  score=-1.5, ok=True)),
        (T.GROUNDING, grounding_pb2.Grounding(timestamp=to_timestamp(NS),
                                              logical_form="(lambda $0 (food $0))",
                                              object_ids=[3, 8], status="ambiguous")),
        (T.PLAN, plan),
    ]


@pytest.mark.parametrize("compression", list(Compression))
def test_project_messages_round_trip_through_a_file(tmp_path: Path,
                                                    compression: Compression) -> None:
    path = tmp_path / "msgs.mcap"
    messages = _project_messages()
    with Recorder(path, options=RecorderOptions(compression=compression,
                                                clock=FixedLatency())) as rec:
        for topic, msg in messages:
            rec.write(topic, msg, capture_ns=NS)
    got = [(t, m) for t, _s, m in read_messages(path)]
    assert got == messages


def test_no_encoder_for_unknown_types() -> None:
    with pytest.raises(LogFormatError, match="no encoder"):
        encode(object())


def test_codec_options_reject_lossy_depth() -> None:
    with pytest.raises(LogFormatError, match="lossless"):
        CodecOptions(depth=ImageCodec.JPEG)
    with pytest.raises(LogFormatError):
        CodecOptions(rgb=ImageCodec.PNG)


def test_corrupt_message_is_reported() -> None:
    with pytest.raises(LogFormatError, match="corrupt"):
        parse_message("kejia.DialogueTurn", b"\xff\xff\xff")
    with pytest.raises(LogFormatError, match="not part"):
        parse_message("acme.Thing", b"")


def test_laser_range_limits_travel_in_the_channel_metadata(tmp_path: Path) -> None:
    from dataclasses import replace

    scan = replace(SAMPLES["laser"][1], range_min=0.1, range_max=25.0)
    path = tmp_path / "laser.mcap"
    with Recorder(path, options=RecorderOptions(clock=FixedLatency())) as rec:
        rec.write(T.LASER_SCAN, scan)
    (_, got), = decode_all(path)
    assert (got.range_min, got.range_max) == (0.1, 25.0)


def test_dialogue_confidence_and_speaker_survive(tmp_path: Path) -> None:
    turn = DialogueTurn(NS, "robot", "Which food? The porridge or the mushroom sauce?", 1.0)
    assert_same(turn, decode(encode(turn)))


@pytest.mark.parametrize("codecs", CODECS, ids=["raw", "compressed"])
@pytest.mark.parametrize("kind", sorted(SAMPLES))
def test_serialize_gives_the_bytes_of_the_message(kind: str, codecs: CodecOptions) -> None:
    from recorder.logformat import serialize

    _topic, sample = SAMPLES[kind]
    cls, parts = serialize(sample, codecs)
    msg = encode(sample, codecs)
    assert cls is type(msg)
    assert b"".join(bytes(p) for p in parts) == msg.SerializeToString()


def test_ground_truth_masks_change_between_frames() -> None:
    rng = np.random.default_rng(1)
    a = S.ground_truth(NS, rng)
    mask = a.instance_mask.copy()
    mask[0:5, 0:5] = 7
    b = GroundTruth(NS + 1, a.frame_id, a.objects, mask)
    for sample in (a, a, b, a):  # repeated and changed masks, in turn
        assert_same(sample, decode(encode(sample)))


_text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)


@settings(max_examples=40, deadline=None)
@given(h=st.integers(1, 40), w=st.integers(1, 40), seed=st.integers(0, 2**32 - 1),
       png=st.booleans())
def test_any_depth_image_round_trips_losslessly(h: int, w: int, seed: int, png: bool) -> None:
    from recorder.samples import DepthImage

    data = np.random.default_rng(seed).integers(0, 65536, size=(h, w), dtype=np.uint16)
    sample = DepthImage(NS, "kinect_rgb", data)
    codecs = CodecOptions(depth=ImageCodec.PNG if png else ImageCodec.RAW)
    msg = encode(sample, codecs)
    assert_same(sample, decode(parse_message(msg.DESCRIPTOR.full_name,
                                             msg.SerializeToString())))


@settings(max_examples=40, deadline=None)
@given(n=st.integers(0, 50), seed=st.integers(0, 2**32 - 1), speaker=_text, text=_text,
       confidence=st.floats(0, 1))
def test_any_scan_and_turn_round_trip(n: int, seed: int, speaker: str, text: str,
                                      confidence: float) -> None:
    from recorder.samples import LaserScan

    rng = np.random.default_rng(seed)
    ranges = rng.uniform(0, 30, n).astype(np.float32)
    ranges[rng.random(n) < 0.1] = np.inf
    scan = LaserScan(NS, "laser", -1.0, 0.01, ranges, rng.uniform(0, 1, n).astype(np.float32))
    got = decode(encode(scan), {"range_min": "0.02", "range_max": "30.0"})
    assert np.array_equal(got.ranges, scan.ranges) and np.array_equal(got.intensities,
                                                                        scan.intensities)
    if n > 1:
        assert got.angle_increment == pytest.approx(scan.angle_increment)
    turn = DialogueTurn(NS, speaker, text, confidence)
    assert_same(turn, decode(encode(turn)))


def test_other_tools_decode_every_topic_from_the_embedded_schemas(tmp_path: Path) -> None:
    """mcap-protobuf-support's decoder builds the classes from the file's schemas alone."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    path = tmp_path / "interop.mcap"
    with Recorder(path, options=RecorderOptions(clock=FixedLatency())) as rec:
        for kind in sorted(SAMPLES):
            rec.write(*SAMPLES[kind])
        for topic, msg in _project_messages():
            rec.write(topic, msg, capture_ns=NS)
    ours = {t: m for t, _s, m in read_messages(path)}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        theirs = {c.topic: p for _s, c, _m, p in reader.iter_decoded_messages()}
    assert set(theirs) == set(ours)
    for topic, proto in theirs.items():
        assert proto.SerializeToString(deterministic=True) == ours[topic].SerializeToString(
            deterministic=True), topic
