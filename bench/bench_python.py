"""The Python module's per-frame cost outside the pipeline's stages (the counterpart of
bench_api's outside_stages_us): PYTHONPATH=build/python /usr/bin/python3 bench/bench_python.py.
A black 640x480 frame, enhancer none, no vocabulary, inline mapping; 5 systems x 2000 frames."""
import os
import statistics
import tempfile
import time

import numpy as np
import darkslam
f = os.path.join(tempfile.gettempdir(), "darkslam_bench_api.yaml")
open(f, "w").write("%YAML:1.0\nCamera.fx: 517.3\nCamera.fy: 516.5\nCamera.cx: 318.6\nCamera.cy: 255.3\nCamera.fps: 30\n")
for ch in (1, 3):
    img = np.zeros((480, 640) if ch == 1 else (480, 640, 3), np.uint8)
    outs = []
    for rep in range(5):
        slam = darkslam.System(f, enhancer="none", vocabulary="none", mapping_thread=False)
        t = 0; tot = 0.0; n = 2000
        for i in range(n):
            t += 33333333
            s = time.perf_counter()
            d = slam.track_details(img, t)
            w = (time.perf_counter() - s) * 1e3
            tot += w - (d["enhance_ms"] + d["extract_ms"] + d["track_ms"])
        outs.append(tot / n * 1e3)
    print(f"python track_details, 640x480 {'gray' if ch == 1 else 'BGR'}: outside the stages median {statistics.median(outs):.1f} us (min {min(outs):.1f}, max {max(outs):.1f}; 5 x 2000 frames)")
