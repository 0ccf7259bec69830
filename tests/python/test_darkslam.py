"""The Python module `darkslam` (python/module.cpp), run by ctest as Python.<case>.

Needs PYTHONPATH=build/python, DARKSLAM_EXE (the CLI) and DARKSLAM_SOURCE_DIR; the cases that
need ../shared skip with a message without it (DARKSLAM_SHARED names another place).
"""
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import unittest

import numpy as np

import darkslam

SOURCE = pathlib.Path(os.environ["DARKSLAM_SOURCE_DIR"])
EXE = os.environ["DARKSLAM_EXE"]
SHARED = pathlib.Path(os.environ.get("DARKSLAM_SHARED") or SOURCE.parent / "shared")
FR1 = SHARED / "data" / "tum_fr1_rpy"


def need_shared(case):
    if not FR1.is_dir():
        case.skipTest(f"../shared not found ({SHARED}; set DARKSLAM_SHARED): skipping a case that needs fr1_rpy")


def first_frames(folder, n):
    """A TUM layout with fr1_rpy's first n frames (its images linked, not copied)."""
    seq = pathlib.Path(folder) / f"fr1_{n}"
    seq.mkdir()
    (seq / "rgb").symlink_to(FR1 / "rgb")
    (seq / "groundtruth.txt").symlink_to(FR1 / "groundtruth.txt")
    (seq / "camera.yaml").write_text((FR1 / "camera.yaml").read_text())
    lines = [l for l in (FR1 / "rgb.txt").read_text().splitlines() if not l.startswith("#")]
    (seq / "rgb.txt").write_text("\n".join(lines[:n]) + "\n")
    return seq


def run_cli(*args):
    r = subprocess.run([EXE, *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise AssertionError(f"darkslam {' '.join(args)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
    return r


class DarkSlamTest(unittest.TestCase):
    def test_same_trajectory_as_cli(self):
        """The acceptance check: the CLI's poses, bit for bit, with a seed and inline mapping."""
        need_shared(self)
        with tempfile.TemporaryDirectory() as tmp:
            seq = first_frames(tmp, 120)
            run_cli("run", "--dataset", str(seq), "--out", f"{tmp}/cli", "--no-mapping-thread", "--seed", "4", "-q")
            slam = darkslam.System(str(seq / "camera.yaml"), seed=4, mapping_thread=False)
            states = []
            for t_ns, img in darkslam.Dataset(str(seq)):
                state, T_w_c = slam.track(img, t_ns)
                self.assertEqual(T_w_c is not None, state == "OK")
                if T_w_c is not None:
                    self.assertEqual((T_w_c.shape, T_w_c.dtype), ((4, 4), np.float64))
                states.append(state)
            self.assertEqual(len(states), 120)
            slam.finish()
            summary = slam.write_outputs(f"{tmp}/py")
            self.assertEqual(summary["frames"], 120)
            for name in ("trajectory.txt", "keyframes.txt", "states.txt", "diagnostics.txt"):
                self.assertEqual(pathlib.Path(f"{tmp}/py/{name}").read_text(),
                                 pathlib.Path(f"{tmp}/cli/{name}").read_text(), f"{name} differs from the CLI's")
            # The arrays hold the file's poses.
            t_ns, poses = slam.trajectory()
            rows = np.loadtxt(f"{tmp}/cli/trajectory.txt", ndmin=2)
            self.assertEqual((t_ns.dtype, poses.shape), (np.int64, (len(rows), 4, 4)))
            np.testing.assert_allclose(t_ns * 1e-9, rows[:, 0], atol=1e-6)
            np.testing.assert_allclose(poses[:, :3, 3], rows[:, 1:4], atol=1e-6)
            points = slam.map_points()
            self.assertEqual(points.shape, (summary["map_points"], 3))
            kf_t, kf_poses = slam.keyframes()
            self.assertEqual(len(kf_t), summary["keyframes"])

    def test_track_details_and_threaded_run(self):
        need_shared(self)
        with tempfile.TemporaryDirectory() as tmp:
            seq = first_frames(tmp, 60)
            slam = darkslam.System(str(seq / "camera.yaml"), enhancer="none")
            details = [slam.track_details(img, t) for t, img in darkslam.Dataset(str(seq))]
            slam.finish()
            self.assertEqual(set(details[-1]), {"state", "T_w_c", "map_id", "keypoints", "inliers", "enhance_ms",
                                                "extract_ms", "track_ms"})
            self.assertGreater(sum(d["state"] == "OK" for d in details), 20)
            self.assertTrue(all(d["keypoints"] > 100 for d in details))
            self.assertGreater(slam.save_map(f"{tmp}/map.dsm"), 0)

    def test_enhance(self):
        dark = np.full((48, 64), 8, np.uint8)
        out = darkslam.enhance(dark, "gamma:g=2")
        self.assertEqual((out.shape, out.dtype), ((48, 64), np.uint8))
        self.assertGreater(out.mean(), 30, "a gamma of 2 lifts 8 DN to about 45")
        color = darkslam.enhance(np.dstack([dark] * 3), "none")
        self.assertEqual(color.shape, (48, 64))
        with self.assertRaisesRegex(ValueError, r"\(H, W\) or \(H, W, 3\)"):
            darkslam.enhance(np.zeros((4, 4, 2), np.uint8), "none")
        with self.assertRaisesRegex(RuntimeError, "nosuch"):
            darkslam.enhance(dark, "nosuch")
        with self.assertRaisesRegex(RuntimeError, "weights of sci_medium not found"):
            darkslam.enhance(dark, "sci:medium", models="/nonexistent")
        if (SHARED / "models").is_dir():  # the example: a learned enhancer
            sci = darkslam.enhance(np.dstack([dark] * 3), "sci:medium", models=str(SHARED / "models"))
            self.assertEqual((sci.shape, sci.dtype), ((48, 64), np.uint8))
            self.assertGreater(sci.mean(), dark.mean() + 5)

    def test_evaluate_gives_the_fields_of_eval_json(self):
        need_shared(self)
        with tempfile.TemporaryDirectory() as tmp:
            seq = first_frames(tmp, 60)
            run_cli("run", "--dataset", str(seq), "--out", f"{tmp}/run", "--no-mapping-thread", "-q")
            gt, est = str(seq / "groundtruth.txt"), f"{tmp}/run/trajectory.txt"
            run_cli("eval", "--gt", gt, "--est", est, "--states", f"{tmp}/run/states.txt", "--json", f"{tmp}/e.json")
            got = darkslam.evaluate(gt, est, states=f"{tmp}/run/states.txt")
            self.assertEqual(got, json.loads(pathlib.Path(f"{tmp}/e.json").read_text()))
            self.assertIn("rmse", got["ate"])
            with self.assertRaisesRegex(RuntimeError, "nothere.txt"):
                darkslam.evaluate(gt, f"{tmp}/nothere.txt")

    def test_bad_input_is_a_clear_error(self):
        with tempfile.TemporaryDirectory() as tmp:
            with self.assertRaisesRegex(RuntimeError, "missing.yaml"):
                darkslam.System(f"{tmp}/missing.yaml")
            cam = pathlib.Path(tmp) / "cam.yaml"
            cam.write_text("%YAML:1.0\nCamera.fx: 100.0\nCamera.fy: 100.0\nCamera.cx: 32.0\nCamera.cy: 24.0\n")
            slam = darkslam.System(str(cam), vocabulary="none", mapping_thread=False)
            with self.assertRaisesRegex(ValueError, "got \\(48\\)"):
                slam.track(np.zeros(48, np.uint8), 1)
            self.assertEqual(slam.track(np.zeros((48, 64), np.uint8), 10), ("NOT_INITIALIZED", None))
            with self.assertRaisesRegex(RuntimeError, "does not increase"):
                slam.track(np.zeros((48, 64), np.uint8), 10)
            with self.assertRaisesRegex(RuntimeError, "not found: /nowhere"):
                darkslam.Dataset("tum:/nowhere")
            with self.assertRaisesRegex(RuntimeError, "fx and fy must be positive"):
                darkslam.System(darkslam.Camera(fx=0, fy=100, cx=32, cy=24))
            by_camera = darkslam.System(darkslam.Camera(fx=100, fy=100, cx=32, cy=24), vocabulary="none",
                                        mapping_thread=False)
            self.assertEqual(by_camera.track(np.zeros((48, 64), np.uint8), 10)[0], "NOT_INITIALIZED")

    def test_readme_example(self):
        """README's Python example, as written there, on fr1_rpy's first 90 frames."""
        need_shared(self)
        readme = (SOURCE / "README.md").read_text()
        m = re.search(r"<!-- example: python -->\n```python\n(.*?)```", readme, re.S)
        self.assertIsNotNone(m, "README.md has no Python example")
        with tempfile.TemporaryDirectory() as tmp:
            seq = first_frames(tmp, 90)
            pathlib.Path(f"{tmp}/example.py").write_text(m.group(1))
            r = subprocess.run([sys.executable, "example.py", str(seq / "camera.yaml"), str(seq)], cwd=tmp,
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            line = r.stdout.strip().splitlines()[-1]
            print(line)
            got = re.match(r"(\d+) poses of 90 frames, (\d+) map points, ATE ([0-9.]+) m", line)
            self.assertIsNotNone(got, line)
            self.assertGreaterEqual(int(got.group(1)), 36)
            self.assertTrue(pathlib.Path(f"{tmp}/out/trajectory.txt").is_file())


if __name__ == "__main__":
    unittest.main()
