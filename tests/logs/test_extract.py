"""Alignment helpers and the MCAP decoder factories."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.errors import LogError
from pipeline.logs.extract import hold_rows, interp_rows, nearest_index, seconds
from pipeline.logs.readers import open_log


def test_nearest_hold_interp():
    t_src = np.array([0, 10, 20, 30], np.int64)
    t_dst = np.array([-5, 0, 4, 5, 6, 29, 40], np.int64)
    np.testing.assert_array_equal(nearest_index(t_src, t_dst), [0, 0, 0, 0, 1, 3, 3])  # ties go left
    np.testing.assert_array_equal(nearest_index(t_src[:1], t_dst), np.zeros(7))
    rows = np.array([[0.0], [1.0], [2.0], [3.0]])
    np.testing.assert_array_equal(hold_rows(t_src, rows, t_dst)[:, 0], [0, 0, 0, 0, 0, 2, 3])
    np.testing.assert_allclose(interp_rows(t_src, rows, t_dst)[:, 0], [0, 0, 0.4, 0.5, 0.6, 2.9, 3])
    assert interp_rows(t_src, rows[:, :0], t_dst).shape == (7, 0)
    assert seconds(1_700_000_000_123_456_789) == "1700000000.123456789"


def test_unknown_message_encoding(tmp_path):
    """A channel no registered decoder factory accepts is a LogError naming the encoding."""
    from mcap.writer import Writer

    p = tmp_path / "json.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("Img", "jsonschema", b"{}")
        cid = w.register_channel("/camera/external/image/compressed", "json", sid)
        w.add_message(cid, log_time=5, publish_time=5, data=json.dumps({"a": 1}).encode())
        w.finish()
    with open_log(p) as src:
        assert src.topics() == {"/camera/external/image/compressed": "Img"}
        with pytest.raises(LogError, match=r"topic /camera/external/image/compressed, message #0, t=0.000000005 s: "
                                           r"no decoder for message encoding 'json'.*Fix: convert the topic"):
            list(src.read(["/camera/external/image/compressed"]))


def test_raw_image_encodings():
    from pipeline.logs.extract import decode_image
    from pipeline.logs.messages import Image

    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    padded = np.zeros((2, 12), np.uint8)  # step 12 > 3 px * 3 bytes: row padding is dropped
    padded[:, :9] = rgb.reshape(2, 9)
    got = decode_image("f", "/cam", 0, 0, Image(False, "rgb8", padded.tobytes(), 3, 2, 12))
    np.testing.assert_array_equal(got, rgb)
    got = decode_image("f", "/cam", 0, 0, Image(False, "bgr8", rgb[..., ::-1].tobytes(), 3, 2, 9))
    np.testing.assert_array_equal(got, rgb)
    mono = np.array([[1, 2, 3], [4, 5, 6]], np.uint8)
    got = decode_image("f", "/cam", 0, 0, Image(False, "mono8", mono.tobytes(), 3, 2, 3))
    np.testing.assert_array_equal(got, np.repeat(mono[..., None], 3, 2))
    with pytest.raises(LogError, match=r"f, topic /cam, message #4, t=0.000000007 s: unsupported raw image encoding "
                                       r"'16UC1'. Expected: one of \['rgb8', 'bgr8', 'mono8'\]"):
        decode_image("f", "/cam", 4, 7, Image(False, "16UC1", b"\0" * 12, 3, 2, 6))
    with pytest.raises(LogError, match=r"raw image data \(5 bytes\) does not match 3x2 rgb8"):
        decode_image("f", "/cam", 0, 0, Image(False, "rgb8", b"\0" * 5, 3, 2, 9))
    with pytest.raises(LogError, match=r"unsupported image format 'tiff'"):
        decode_image("f", "/cam", 0, 0, Image(True, "tiff", b"\0" * 5))


@pytest.mark.parametrize("fmt", ["jpeg", "raw"])
def test_fast_image_cdr_matches_the_generic_decoder(tmp_path, fmt):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from pipeline.logs.messages import from_ros
    from pipeline.logs.readers.cdr_fast import FAST
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    b = synthetic_play(n_frames=3, width=13, height=7)  # odd sizes exercise the CDR padding
    p = write_mcap(tmp_path / "x.mcap", b, image_format=fmt)
    n = 0
    with open(p, "rb") as f:
        for schema, _, msg, generic in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if schema.name in FAST:
                assert FAST[schema.name](msg.data) == from_ros(schema.name, generic)
                assert FAST[schema.name](msg.data[:-3]) is None  # cut short: the caller falls back
                n += 1
    assert n == 3


def test_camera_track_preallocated_equals_collected(tmp_path):
    """Frames resized into a preallocated array (count from the index) equal the collected ones,
    also when the index under-counts."""
    from pipeline.logs import extract as x
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    p = write_mcap(tmp_path / "x.mcap", synthetic_play(n_frames=7, width=64, height=48))
    outs = []
    for cap in (None, 7, 3):
        with open_log(p) as src:
            tr = x.CameraTrack(p, "/camera/external/image/compressed", (32, 32), capacity=cap)
            x.consume(src, [tr])
            outs.append(tr.finish()[1])
    assert outs[0].shape == (7, 32, 32, 3) and outs[0].std() > 10
    np.testing.assert_array_equal(outs[0], outs[1])
    np.testing.assert_array_equal(outs[0], outs[2])
