"""LeRobot v3.0 dataset folders (``meta/info.json``) as play logs, read with pyarrow and PyAV.

The whole folder is one log: its episodes follow one another in episode order, each shifted in
time so that it starts one frame period after the previous one ended (times stay strictly
increasing; a segment boundary falls at each seam). Topics:

- ``observation.state`` -> ``/joint_states`` (JointState; names from the feature, velocities from
  ``observation.velocity`` when present); ``action`` -> ``/action`` (Float64MultiArray);
- each camera ``observation.images.NAME`` (video, or image bytes in the parquet) ->
  ``/camera/NAME/image_raw``. Remap other names with ``[stages.ingest.topics]``, e.g.
  ``"camera.external" = "/camera/top/image_raw"``.

Frame times are ``timestamp`` (s from the episode start); a camera frame is the video frame
nearest ``from_timestamp + timestamp`` of its episode.
"""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from pipeline.errors import LogError, MissingExtraError
from schemas import lerobot as F
from pipeline.logs.messages import Image, Joints, Vector
from pipeline.logs.readers import LOG_READERS
from pipeline.logs.readers.base import LogSource, Record
from schemas.contract import RAW_IMAGE_TOPIC

FOLDER_MARKERS = (F.INFO_PATH,)
FIX = "check the dataset against LeRobot v3.0 (meta/info.json, meta/episodes, data/, videos/), or re-download it"


class _VideoCursor:
    """Sequential frames of one video file; ``at(t_s)`` returns the frame nearest t_s (forward only, else reopen)."""

    def __init__(self, path: Path):
        self.path, self._c, self._it, self._buf = path, None, None, []

    def _open(self) -> None:
        import av

        if self._c is not None:
            self._c.close()
        self._c = av.open(str(self.path))
        s = self._c.streams.video[0]
        self._it = ((float(Fraction(f.pts) * f.time_base), f) for f in self._c.decode(s))
        self._buf = []  # the last two frames decoded: (t_s, frame)

    def at(self, t_s: float) -> np.ndarray:
        if self._it is None or (self._buf and t_s < self._buf[0][0] - 1e-6):
            self._open()
        while not self._buf or self._buf[-1][0] < t_s:
            nxt = next(self._it, None)
            if nxt is None:
                break
            self._buf = (self._buf + [nxt])[-2:]
        if not self._buf:
            raise LogError(str(self.path), f"no video frame near t={t_s:.3f} s", expected="a frame per data row", fix=FIX)
        t, fr = min(self._buf, key=lambda b: abs(b[0] - t_s))
        if abs(t - t_s) > 0.5:
            raise LogError(str(self.path), f"nearest video frame to t={t_s:.3f} s is at {t:.3f} s",
                           expected="video frames at the data rows' timestamps", fix=FIX)
        return fr.to_ndarray(format="rgb24")  # (H, W, 3)

    def close(self) -> None:
        if self._c is not None:
            self._c.close()


class LeRobotSource(LogSource):
    def __init__(self, path: Path):
        try:
            import pyarrow.parquet as pq
        except ImportError:
            raise MissingExtraError("pyarrow", "lerobot", "reading LeRobot datasets") from None
        self.path = path
        try:
            self.info = json.loads((path / F.INFO_PATH).read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise LogError(str(path / F.INFO_PATH), f"unreadable ({e})", fix=FIX) from None
        ver = str(self.info.get("codebase_version", ""))
        if not ver.startswith("v3."):
            raise LogError(str(path / F.INFO_PATH), f"codebase_version {ver!r}", expected="v3.x",
                           fix="convert it with LeRobot's v2.1 -> v3.0 script")
        self.format = f"lerobot/{ver}"
        feats = self.info.get("features", {})
        self.fps = float(self.info.get("fps") or 0)
        self.cameras = {k[len(F.IMAGE_PREFIX):]: k for k, v in feats.items()
                        if k.startswith(F.IMAGE_PREFIX) and v.get("dtype") in ("video", "image")}
        missing = [k for k in (F.STATE_KEY, F.ACTION_KEY) if k not in feats]
        if missing or self.fps <= 0:
            raise LogError(str(path / F.INFO_PATH), f"features lack {missing}" if missing else "fps missing",
                           expected=f"{F.STATE_KEY} and {F.ACTION_KEY} features and a positive fps",
                           fix="only datasets with robot state and actions can be play data")
        self.joint_names = list(feats[F.STATE_KEY].get("names") or [])
        try:
            ep_files = sorted((path / "meta" / "episodes").rglob("*.parquet"))
            self.episodes = sorted((r for f in ep_files for r in pq.read_table(f).to_pylist()),
                                   key=lambda r: r["episode_index"])
            self._data_files = sorted((path / "data").rglob("*.parquet"))
        except Exception as e:  # noqa: BLE001 - bad parquet
            raise LogError(str(path), f"unreadable episode or data parquet ({type(e).__name__}: {e})", fix=FIX) from None
        if not self.episodes or not self._data_files:
            raise LogError(str(path), "no episodes or no data files", expected="meta/episodes/*.parquet and data/*.parquet",
                           fix=FIX)

    def topics(self) -> dict[str, str]:
        out = {"/joint_states": "sensor_msgs/msg/JointState", "/action": "std_msgs/msg/Float64MultiArray"}
        out.update({RAW_IMAGE_TOPIC.format(name=c): "sensor_msgs/msg/Image" for c in self.cameras})
        return out

    def message_counts(self) -> dict[str, int]:
        n = int(sum(int(e["length"]) for e in self.episodes))
        return {t: n for t in self.topics()}

    def metadata(self) -> dict[str, dict[str, str]]:
        tasks = sorted({t for e in self.episodes for t in (e.get("tasks") or [])})
        return {"lerobot": {"codebase_version": self.format.split("/", 1)[1], "tasks": json.dumps(tasks),
                            "episodes": str(len(self.episodes))}}

    def _rows(self) -> Iterator[dict]:
        import pyarrow.parquet as pq

        for f in self._data_files:
            yield from pq.read_table(f).to_pylist()

    def read(self, topics: Iterable[str]) -> Iterator[Record]:
        want = set(topics)
        cams = {c: k for c, k in self.cameras.items() if RAW_IMAGE_TOPIC.format(name=c) in want}
        by_ep = {int(e["episode_index"]): e for e in self.episodes}
        offsets, t_off = {}, 0.0  # episode -> start time in the log, s
        for e in self.episodes:
            offsets[int(e["episode_index"])] = t_off
            t_off += (int(e["length"]) + 1) / self.fps  # one frame period between episodes
        cursors: dict[Path, _VideoCursor] = {}
        counts = {t: 0 for t in want}
        try:
            for i, r in enumerate(sorted(self._rows(), key=lambda r: r["index"])):
                ep = int(r["episode_index"])
                if ep not in by_ep:
                    raise LogError(str(self.path), f"data row {r['index']} names episode {ep}, which meta/episodes lacks",
                                   fix=FIX)
                t_ns = int(round((offsets[ep] + float(r["timestamp"])) * 1e9))
                for c, key in cams.items():
                    topic = RAW_IMAGE_TOPIC.format(name=c)
                    yield topic, counts[topic], t_ns, self._image(key, by_ep[ep], r, cursors)
                    counts[topic] += 1
                if "/joint_states" in want:
                    vel = np.asarray(r.get(F.VELOCITY_KEY) or [], np.float64)
                    pos = np.atleast_1d(np.asarray(r[F.STATE_KEY], np.float64))
                    names = self.joint_names or [f"joint{j}" for j in range(len(pos))]
                    yield "/joint_states", counts["/joint_states"], t_ns, Joints(names, pos, vel)
                    counts["/joint_states"] += 1
                if "/action" in want:
                    yield "/action", counts["/action"], t_ns, Vector(np.atleast_1d(np.asarray(r[F.ACTION_KEY], np.float64)))
                    counts["/action"] += 1
        finally:
            for cur in cursors.values():
                cur.close()

    def _image(self, key: str, ep: dict, row: dict, cursors: dict) -> Image:
        if self.info["features"][key]["dtype"] == "image":  # {"bytes": png/jpeg, "path": ...} in the parquet
            data = (row.get(key) or {}).get("bytes") or b""
            fmt = "png" if data[:4] == b"\x89PNG" else "jpeg"
            return Image(True, fmt, bytes(data))
        rel = self.info["video_path"].format(video_key=key, chunk_index=ep[f"videos/{key}/chunk_index"],
                                             file_index=ep[f"videos/{key}/file_index"])
        p = self.path / rel
        if p not in cursors:
            cursors[p] = _VideoCursor(p)
        rgb = cursors[p].at(float(ep[f"videos/{key}/from_timestamp"]) + float(row["timestamp"]))
        h, w = rgb.shape[:2]
        return Image(False, "rgb8", rgb.tobytes(), w, h, 3 * w)


@LOG_READERS.register("lerobot")
def open_lerobot(path: Path) -> LeRobotSource | None:
    if not (path.is_dir() and (path / F.INFO_PATH).is_file()):
        return None
    return LeRobotSource(path)
