"""Render a picture of a rerun file with a headless viewer: ``docs/view.png``.

    .venv/bin/kejia view recordings/table1.mcap --save /tmp/table1.rrd --no-timings
    .venv/bin/python scripts/view_png.py /tmp/table1.rrd docs/view.png --frame 20

Needs a Vulkan driver (Debian: ``mesa-vulkan-drivers``, the software rasteriser lavapipe:
slow, a minute or more). The viewer is started on 127.0.0.1 at ``--port``, opens the file,
moves the time cursor to Kinect frame ``--frame`` and saves the whole window.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rrd", type=Path)
    parser.add_argument("png", type=Path)
    parser.add_argument("--frame", type=int, default=20, help="Kinect frame (default 20)")
    parser.add_argument("--port", type=int, default=9877, help="viewer port (default 9877)")
    parser.add_argument("--size", default="1280x800", help="window size (default 1280x800)")
    parser.add_argument("--wait", type=float, default=60.0,
                        help="seconds to let the viewer load and draw (default 60)")
    args = parser.parse_args()
    from rerun.experimental import ViewerClient

    rerun = Path(sys.executable).parent / "rerun"
    # a fresh state folder: no blueprint or recording remembered from an earlier session
    state = tempfile.mkdtemp(prefix="kejia-viewer-")
    env = {**os.environ, "XDG_DATA_HOME": state, "XDG_CONFIG_HOME": state,
           "XDG_CACHE_HOME": state}
    viewer = subprocess.Popen([str(rerun), "--headless", "--renderer", "vulkan", "--bind",
                               "127.0.0.1", "--port", str(args.port), "--window-size",
                               args.size, "--hide-welcome-screen"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                              start_new_session=True)
    try:
        client = None
        for _ in range(60):
            try:
                candidate = ViewerClient.connect(f"rerun+http://127.0.0.1:{args.port}/proxy")
                candidate.get_state()
            except Exception:  # the viewer is not up yet
                time.sleep(1)
            else:
                client = candidate
                break
        if client is None:
            raise SystemExit("the viewer did not start within 60 s")
        client.open(str(args.rrd.resolve()))
        time.sleep(args.wait / 2)
        client.set_time("frame", sequence=args.frame, play_state="paused")
        time.sleep(args.wait / 2)
        args.png.parent.mkdir(parents=True, exist_ok=True)
        target = args.png.resolve()
        target.unlink(missing_ok=True)
        # a software rasteriser on a loaded machine misses the client's 15 s deadline,
        # the first request after start-up most of all: ask again until a file appears
        for _ in range(20):
            try:
                client.save_screenshot(str(target))
            except TimeoutError:
                time.sleep(5)
            if target.exists():
                break
        if not target.exists():
            raise SystemExit(f"the viewer wrote no screenshot to {target}")
        print(f"wrote {args.png}")
    finally:
        # the rerun script starts the viewer binary as a child: stop the whole group
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait(timeout=30)
        shutil.rmtree(state, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
