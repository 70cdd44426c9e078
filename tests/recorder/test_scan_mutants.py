"""The MCAP scanner behind recovery and info, on one small file damaged by hand in each
way it handles (issue 15: the mutation run found these paths tested only by the slow
fuzz test). Each case knows which messages must come back and which region is reported."""

from __future__ import annotations

import io
import struct

import pytest
from mcap.opcode import Opcode
from mcap.records import Chunk, Message
from mcap.writer import CompressionType, Writer

from recorder.records import chunk_records
from recorder.scan import NotMcapError, ScanState, scan

_N = 20


def _file() -> bytes:
    """Six uncompressed chunks of 100-byte messages, then the summary and footer."""
    out = io.BytesIO()
    w = Writer(out, chunk_size=420, compression=CompressionType.NONE)
    w.start("test", "kejia-tests")
    sid = w.register_schema("s", "raw", b"")
    cid = w.register_channel("/t", "raw", sid)
    for i in range(_N):
        w.add_message(cid, i * 1000, bytes([i]) * 100, i * 1000, sequence=i)
    w.finish()
    return out.getvalue()


def _records(buf: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, length) of the top-level records of an intact file."""
    out, pos = [], 8
    while pos + 9 <= len(buf) - 8:
        opcode, length = struct.unpack_from("<BQ", buf, pos)
        out.append((pos, opcode, length))
        pos += 9 + length
    return out


def _chunks(buf: bytes) -> list[tuple[int, int]]:
    return [(pos, length) for pos, op, length in _records(buf) if op == Opcode.CHUNK]


def _in_chunk(buf: bytes) -> list[list[int]]:
    """The message sequences of each chunk of an intact file."""
    chunks = [r for r in scan(buf, ScanState(), expand_chunks=False) if isinstance(r, Chunk)]
    return [[m.sequence for m in chunk_records(c) if isinstance(m, Message)] for c in chunks]


def _before(buf: bytes, k: int) -> list[int]:
    return [s for seqs in _in_chunk(buf)[:k] for s in seqs]


def _scan(buf: bytes, **kw: bool) -> tuple[list[int], ScanState]:
    state = ScanState()
    seqs = [r.sequence for r in scan(buf, state, **kw) if isinstance(r, Message)]
    return seqs, state


_ALL = list(range(_N))


def test_the_file_has_six_chunks_and_scans_whole() -> None:
    buf = _file()
    assert len(_chunks(buf)) == 6 and all(len(seqs) >= 3 for seqs in _in_chunk(buf)[:5])
    assert _before(buf, 6) == _ALL
    seqs, state = _scan(buf)
    assert seqs == _ALL
    assert state.footer and not state.truncated and not state.regions
    assert state.complete_chunks == 6 and state.complete_bytes == len(buf)


def test_one_or_two_damaged_magic_bytes_are_a_harmless_region() -> None:
    buf = bytearray(_file())
    buf[1] ^= 0xFF
    for flip in (None, 6):
        if flip is not None:
            buf[flip] ^= 0xFF
        seqs, state = _scan(bytes(buf))
        assert seqs == _ALL and state.size == len(buf)
        assert [(r.offset, r.length, r.what, r.reason, r.fatal) for r in state.regions] == [
            (0, 8, "magic", "damaged magic bytes", False)]
    buf[3] ^= 0xFF
    with pytest.raises(NotMcapError, match="magic"):
        list(scan(bytes(buf), ScanState()))
    with pytest.raises(NotMcapError, match="empty"):
        list(scan(b"", ScanState()))


def test_a_damaged_chunk_length_is_read_with_the_chunks_own_sizes() -> None:
    buf = bytearray(_file())
    pos, length = _chunks(bytes(buf))[1]
    struct.pack_into("<Q", buf, pos + 1, length + 1000)
    seqs, state = _scan(bytes(buf))
    assert seqs == _ALL
    assert [(r.what, r.fatal, r.offset, r.length) for r in state.regions] == [
        ("chunk", False, pos, 9)]
    assert state.regions[0].reason.startswith(f"damaged length field ({length + 1000}); read "
                                              f"with the length its own fields give ({length})")
    assert state.complete_chunks == 6 and state.footer
    # the file cut right after that chunk: everything up to it is complete
    end = pos + 9 + length
    seqs, state = _scan(bytes(buf[:end]))
    assert seqs == _before(_file(), 2) and state.complete_bytes == end and state.truncated


def test_garbage_between_chunks_is_skipped_to_the_next_record() -> None:
    buf = _file()
    pos, _length = _chunks(buf)[2]
    junk = b"\xff" * 40
    damaged = buf[:pos] + junk + buf[pos:]
    seqs, state = _scan(damaged)
    assert seqs == _ALL
    assert [(r.offset, r.length) for r in state.regions] == [(pos, len(junk))]
    assert state.regions[0].reason == f"damaged record header (opcode 0xff, length {2**64 - 1})"
    assert state.footer and not state.truncated


def test_a_corrupt_chunk_loses_only_its_own_messages() -> None:
    buf = bytearray(_file())
    pos, length = _chunks(bytes(buf))[2]
    buf[pos + 9 + length - 5] ^= 0xFF  # inside its records: the CRC no longer matches
    seqs, state = _scan(bytes(buf))
    lost = set(_in_chunk(bytes(_file()))[2])
    assert seqs == [s for s in _ALL if s not in lost]
    assert state.bad_chunks == 1 and len(state.regions) == 1
    assert state.regions[0].what == "chunk" and state.regions[0].offset == pos
    assert state.footer


def test_a_file_cut_between_chunks_keeps_every_chunk_and_says_so() -> None:
    buf = _file()
    pos, length = _chunks(buf)[3]
    seqs, state = _scan(buf[:pos + 9 + length])
    assert seqs == _before(buf, 4)
    assert state.truncated and "without a footer" in state.reason
    assert [(r.offset, r.length, r.what, r.counted, r.fatal) for r in state.regions] == [
        (pos + 9 + length, 0, "end of file", False, False)]
    assert "an interrupted recording" in state.regions[0].reason
    assert state.complete_bytes == pos + 9 + length


def test_a_file_of_the_magic_only() -> None:
    seqs, state = _scan(_file()[:8])
    assert seqs == [] and state.truncated and state.complete_bytes == 8
    assert [(r.offset, r.length) for r in state.regions] == [(8, 0)]


def test_a_file_cut_after_a_whole_record_header() -> None:
    # nine bytes of the chunk remain: its header is whole, its body missing
    buf = _file()
    pos, length = _chunks(buf)[3]
    seqs, state = _scan(buf[:pos + 9])
    assert seqs == _before(buf, 3)
    assert state.reason == (f"record (opcode 0x06) at byte {pos} needs {length} bytes, "
                            "the file has 0")


def test_a_file_cut_inside_the_first_chunk_which_holds_the_channel() -> None:
    # the chunk's own (uncompressed) schema and channel records are no resync points
    buf = _file()
    pos, length = _chunks(buf)[0]
    seqs, state = _scan(buf[:pos + 9 + length - 60])
    assert seqs == _in_chunk(buf)[0][:-1]
    assert [(r.offset, r.what) for r in state.regions] == [(pos, "end of file")]


def test_a_file_cut_inside_a_summary_record() -> None:
    buf = _file()
    pos, _opcode, length = _records(buf)[-2]
    seqs, state = _scan(buf[:pos + 9 + length // 2])
    assert seqs == _ALL and state.truncated
    assert state.reason.startswith(f"record (opcode 0x{_opcode:02x}) at byte {pos} needs")


def test_a_damaged_length_of_a_summary_record_is_skipped() -> None:
    buf = bytearray(_file())
    pos, _opcode, length = _records(bytes(buf))[-2]
    struct.pack_into("<Q", buf, pos + 1, 10**9)
    seqs, state = _scan(bytes(buf))
    assert seqs == _ALL and state.footer and not state.truncated
    assert [(r.offset, r.length, r.what) for r in state.regions] == [(pos, 9 + length, "record")]


def test_one_byte_of_garbage_before_a_chunk() -> None:
    buf = _file()
    pos, _length = _chunks(buf)[2]
    seqs, state = _scan(buf[:pos] + b"\xff" + buf[pos:])
    assert seqs == _ALL
    assert [(r.offset, r.length) for r in state.regions] == [(pos, 1)]


@pytest.mark.parametrize("cut", [1, 5, 8])
def test_a_file_cut_inside_a_record_header(cut: int) -> None:
    buf = _file()
    pos, _length = _chunks(buf)[3]
    seqs, state = _scan(buf[:pos + cut])
    assert seqs == _before(buf, 3)
    assert state.truncated and state.reason == f"record header cut off at byte {pos}"
    assert [(r.what, r.offset, r.length, r.counted) for r in state.regions] == [
        ("end of file", pos, cut, False)]
    assert state.regions[0].reason == f"a record header is cut off at byte {pos}"
    assert state.complete_bytes == pos


@pytest.mark.parametrize("salvage", [True, False])
def test_a_file_cut_inside_a_chunk_salvages_its_complete_messages(salvage: bool) -> None:
    buf = _file()
    pos, length = _chunks(buf)[3]
    cut = pos + 9 + length - 60  # part of the last message is missing
    seqs, state = _scan(buf[:cut], salvage=salvage)
    saved = _in_chunk(buf)[3][:-1] if salvage else []
    assert seqs == _before(buf, 3) + saved
    assert state.truncated and state.reason == (
        f"record (opcode 0x06) at byte {pos} needs {length} bytes, the file has {cut - pos - 9}")
    (region,) = state.regions
    assert (region.what, region.offset, region.length) == ("end of file", pos, cut - pos)
    assert region.reason == (f"the file ends inside a chunk (cut off after {cut - pos} of its "
                             f"{9 + length} bytes)") and region.counted is False
    assert region.salvaged == len(saved) and state.salvaged == len(saved)


def test_a_footer_without_its_closing_magic() -> None:
    buf = _file()
    seqs, state = _scan(buf[:-8])
    assert seqs == _ALL
    assert state.footer and not state.truncated
    assert [(r.offset, r.length, r.what, r.reason, r.fatal) for r in state.regions] == [
        (len(buf) - 8, 0, "closing magic", "missing or damaged", False)]
    assert state.complete_bytes == len(buf) - 8
    # bytes after the closing magic are not part of the recording
    seqs, state = _scan(buf + b"trailing")
    assert seqs == _ALL and not state.regions and state.complete_bytes == len(buf)


def test_corrupt_bytes_to_the_end_of_the_file() -> None:
    buf = _file()
    pos, _length = _chunks(buf)[4]
    seqs, state = _scan(buf[:pos] + b"\xfe" * 300)
    assert seqs == _before(buf, 4)
    assert state.truncated and state.reason == f"corrupt bytes from byte {pos}"
    assert [(r.what, r.offset, r.length, r.counted) for r in state.regions] == [
        ("data", pos, 300, False)]
    assert state.regions[0].reason == f"no valid record from byte {pos} to the end"


def _summary_channel(buf: bytes) -> tuple[int, int]:
    """(offset, length) of the channel record in the summary section."""
    return [(pos, length) for pos, op, length in _records(buf) if op == Opcode.CHANNEL][-1]


def test_a_record_that_does_not_parse_is_a_region_of_its_own_length() -> None:
    buf = bytearray(_file())
    pos, length = _summary_channel(bytes(buf))
    struct.pack_into("<I", buf, pos + 9 + 2 + 2, 10**6)  # the topic's length: far too long
    seqs, state = _scan(bytes(buf))
    assert seqs == _ALL and state.footer and not state.truncated
    assert [(r.offset, r.length, r.what, r.fatal) for r in state.regions] == [
        (pos, 9 + length, "channel record", True)]
    assert state.regions[0].reason and state.bad_chunks == 0


def test_a_record_that_does_not_parse_and_whose_length_is_damaged() -> None:
    buf = bytearray(_file())
    pos, length = _summary_channel(bytes(buf))
    struct.pack_into("<I", buf, pos + 9 + 2 + 2, 10**6)
    struct.pack_into("<Q", buf, pos + 1, length + 3)  # its end is no record start
    seqs, state = _scan(bytes(buf))
    assert seqs == _ALL and state.footer and not state.truncated
    (region,) = state.regions
    assert (region.offset, region.what, region.counted) == (pos, "channel record", True)
    assert region.length == 9 + length and region.reason.endswith("(and its length is damaged)")


def test_a_damaged_chunk_header_that_cannot_be_repaired() -> None:
    buf = bytearray(_file())
    pos, length = _chunks(bytes(buf))[2]
    struct.pack_into("<Q", buf, pos + 1, 10**9)
    struct.pack_into("<I", buf, pos + 9 + 28, 99)  # its compression name's length, too
    seqs, state = _scan(bytes(buf))
    lost = set(_in_chunk(_file())[2])
    assert seqs == [s for s in _ALL if s not in lost]
    assert [(r.offset, r.length, r.what) for r in state.regions] == [(pos, 9 + length, "chunk")]


def _top(buf: bytes, opcode: int) -> int:
    """The offset of the last top-level record with ``opcode``."""
    return [pos for pos, op, _length in _records(buf) if op == opcode][-1]


def test_a_record_that_parses_is_no_resync_point_when_garbage_follows_it() -> None:
    # a data-end record (any 4 bytes parse) inside the garbage, followed by more garbage
    buf = _file()
    pos, _length = _chunks(buf)[2]
    decoy = bytes([Opcode.DATA_END]) + struct.pack("<Q", 4) + b"\0\0\0\0"
    junk = b"\xff" * 10 + decoy + b"\xff" * 19
    damaged = buf[:pos] + junk + buf[pos:]
    # after the decoy, a message header whose record would end 9 bytes past the file's end
    at = pos + 10 + len(decoy)
    overrun = bytes([Opcode.MESSAGE]) + struct.pack("<Q", len(damaged) - at)
    damaged = damaged[:at] + overrun + damaged[at + 9:]
    seqs, state = _scan(damaged)
    assert seqs == _ALL
    assert [(r.offset, r.length) for r in state.regions] == [(pos, len(junk))]


def test_a_top_level_message_in_a_chunked_file_is_no_resync_point() -> None:
    buf = _file()
    pos, _length = _chunks(buf)[2]
    body = struct.pack("<HIQQ", 1, 999, 5, 5) + b"x" * 20
    decoy = bytes([Opcode.MESSAGE]) + struct.pack("<Q", len(body)) + body
    junk = b"\xff" * 10 + decoy
    seqs, state = _scan(buf[:pos] + junk + buf[pos:])
    assert seqs == _ALL
    assert [(r.offset, r.length) for r in state.regions] == [(pos, len(junk))]


@pytest.mark.parametrize("magic", [True, False])
def test_garbage_before_the_footer(magic: bool) -> None:
    # resync lands on the footer, which ends at the closing magic or at the end of the file
    buf = _file() if magic else _file()[:-8]
    pos = _top(buf, Opcode.FOOTER)
    junk = b"\xff" * 12
    seqs, state = _scan(buf[:pos] + junk + buf[pos:])
    assert seqs == _ALL and state.footer and not state.truncated
    assert (state.regions[0].offset, state.regions[0].length) == (pos, len(junk))
    assert len(state.regions) == (1 if magic else 2)


def test_garbage_before_the_record_before_the_footer() -> None:
    # no closing magic: the record resync finds is followed by a footer that ends the file
    buf = _file()[:-8]
    records = _records(buf + b"\0" * 8)
    pos = records[-2][0]
    junk = b"\xff" * 12
    seqs, state = _scan(buf[:pos] + junk + buf[pos:])
    assert seqs == _ALL and state.footer
    assert (state.regions[0].offset, state.regions[0].length) == (pos, len(junk))


def test_a_chunk_whose_fields_do_not_fill_its_length() -> None:
    buf = bytearray(_file())
    pos, _length = _chunks(bytes(buf))[2]
    struct.pack_into("<I", buf, pos + 9 + 28, 4)  # a 4-byte compression name: "none" is 0
    seqs, state = _scan(bytes(buf))
    lost = set(_in_chunk(_file())[2])
    assert seqs == [s for s in _ALL if s not in lost]
    assert state.bad_chunks == 1 and [(r.offset, r.what) for r in state.regions] == [
        (pos, "chunk")]


def test_a_record_that_does_not_parse_with_nothing_valid_after_it() -> None:
    buf = bytearray(_file())
    pos, length = _summary_channel(bytes(buf))
    struct.pack_into("<I", buf, pos + 9 + 2 + 2, 10**6)
    struct.pack_into("<Q", buf, pos + 1, length + 3)
    cut = bytes(buf[:pos + 9 + length + 3]) + b"\xff" * 5  # no record fits after it
    seqs, state = _scan(cut)
    assert seqs == _ALL
    assert state.truncated and state.reason == f"corrupt bytes from byte {pos}"
    (region,) = state.regions
    assert (region.offset, region.length, region.counted) == (pos, len(cut) - pos, False)


def test_only_the_real_closing_magic_makes_a_records_end_believable() -> None:
    # a record that does not parse, then 8 bytes that are not the closing magic: its
    # length is not confirmed by them, so the region runs to the end of the file
    buf = bytearray(_file())
    pos, length = _summary_channel(bytes(buf))
    struct.pack_into("<I", buf, pos + 9 + 2 + 2, 10**6)
    damaged = bytes(buf[:pos + 9 + length]) + b"\x89MCAP0\r\x00"
    seqs, state = _scan(damaged)
    assert seqs == _ALL
    assert state.truncated and state.reason == f"corrupt bytes from byte {pos}"
    (region,) = state.regions
    assert (region.offset, region.length, region.what, region.counted) == (
        pos, len(damaged) - pos, "channel record", False)
    assert region.reason.endswith("(and its length is damaged)")


@pytest.mark.parametrize(("opcode", "what", "field"), [
    (Opcode.STATISTICS, "statistics", 42), (Opcode.MESSAGE_INDEX, "message index", 2)])
def test_a_damaged_index_or_statistics_record_is_not_fatal(opcode: int, what: str,
                                                           field: int) -> None:
    # the reader can do without indexes and statistics: their damage loses no data
    buf = bytearray(_file())
    pos = next(p for p, op, _length in _records(bytes(buf)) if op == opcode)
    length = struct.unpack_from("<Q", buf, pos + 1)[0]
    struct.pack_into("<I", buf, pos + 9 + field, 10**6)  # an array's length: far too long
    seqs, state = _scan(bytes(buf))
    assert seqs == _ALL and state.footer and not state.truncated
    assert [(r.offset, r.length, r.what, r.counted, r.fatal) for r in state.regions] == [
        (pos, 9 + length, what, True, False)]
    assert state.bad_chunks == 0


def test_each_chunk_that_does_not_parse_is_counted() -> None:
    buf = bytearray(_file())
    chunks = _chunks(bytes(buf))
    for k in (2, 4):
        struct.pack_into("<I", buf, chunks[k][0] + 9 + 28, 4)  # fields short of its length
    seqs, state = _scan(bytes(buf))
    lost = set(_in_chunk(_file())[2]) | set(_in_chunk(_file())[4])
    assert seqs == [s for s in _ALL if s not in lost]
    assert state.bad_chunks == 2 and state.complete_chunks == 4
    assert [(r.offset, r.what, r.fatal) for r in state.regions] == [
        (chunks[2][0], "chunk", True), (chunks[4][0], "chunk", True)]
