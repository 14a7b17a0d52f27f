"""Screenshots of the recordings in rerun's native viewer under Xvfb: a check by looking.

    python scripts/screenshots.py [--out DIR] [--sweep DIR] [--readme]

Plans map2 with MOPSO and NSGA-II (seed 0, the default budget) and NSGA-II with the
geodesic distance (its cost-to-go heat map) unless ``--sweep`` gives a sweep directory
that holds them, then writes into DIR (default results/screenshots/):

- ``nsga2_first.png``, ``nsga2_middle.png``, ``nsga2_end.png``: one run at its first step
  (where a file opens: paused at evaluation 0), at the start of its middle step and at the
  end (the recording is cut after that time, so the progress plot ends there too, and the
  cursor is put there: by a following time panel up to rerun 0.44, else see below);
- ``view_middle.png``: ``python -m experiments view`` of MOPSO and NSGA-II side by side;
- ``geodesic_middle.png``: the geodesic run with the heat map under the arena.

Each PNG is checked (it exists, is 1600 x 1000 points or more, and is not one flat colour);
the script exits 1 when one fails. ``--readme`` also writes docs/img/recording.png (the
README's picture, halved in size).

rerun 0.38-0.44: the native viewer under ``xvfb-run`` (Debian: apt-get install xvfb
mesa-vulkan-drivers; xdotool, optional, parks the pointer off the views), placed by the
blueprint's play state; software rendering works, slowly (10-60 s per screenshot on a
busy 2-core machine). rerun 0.45 and later have no play state in a blueprint: a headless
viewer (``rerun --headless``; Mesa's lavapipe is enough, no X) is put at the shot's time
and paused over rerun's viewer control API (experiments.viz.viewer_control), then saves the
screenshot itself.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import rerun as rr
from rerun.chunk import Chunk, RrdReader

from experiments.viz import blueprint as layout  # `blueprint` is a Blueprint object below
from experiments.viz import view, viewer_control

ROOT = Path(__file__).resolve().parents[1]
WINDOW = "1600x1000"
SHOT_ATTEMPTS = 3  # tries per screenshot (see screenshot())


def plan_runs(out: Path) -> Path:
    """The map2 sweep (MOPSO, NSGA-II, seed 0) and a geodesic NSGA-II run, under ``out``."""
    sweep = out / "sweep"
    shutil.rmtree(sweep, ignore_errors=True)
    run = [sys.executable, "-m", "experiments", "run"]
    subprocess.run(run + ["-m", "seed=0", "arena=map2", "algorithm=mopso,nsga2",
                          f"hydra.sweep.dir={sweep}"], check=True, cwd=ROOT)
    subprocess.run(run + ["arena=map2", "algorithm=nsga2", "seed=0", "planner.distance=geodesic",
                          f"hydra.run.dir={sweep / 'map2_nsga2_seed0_geodesic'}"],
                   check=True, cwd=ROOT)
    return sweep


def step_starts(rrd: Path, box: str = "/world/box") -> list[int]:
    """The ``evaluations`` time of every step (and of the final pose) in a recording."""
    times: list[int] = []
    for c in RrdReader(rrd).stream().to_chunks():
        if c.entity_path.endswith(box) and not c.is_static:
            times += c.to_record_batch().column(layout.EVAL_TIMELINE).to_pylist()
    return sorted(set(times))


def cut(src: Path, dst: Path, until: int | None, blueprint: object) -> Path:
    """Copy ``src`` to ``dst`` keeping temporal rows at evaluations <= ``until``, with
    ``blueprint`` (a following time panel: up to rerun 0.44 the viewer opens at the end of
    the data; later releases ignore it and the cursor is placed over the control API)."""
    rec = rr.RecordingStream(application_id="boxpush", recording_id=f"shot_{dst.stem}")
    rr.set_log_time_enabled(False, recording=rec)
    rec.save(dst)
    rec.send_blueprint(blueprint, make_active=True, make_default=True)
    kept = []
    for c in RrdReader(src).stream().to_chunks():
        if c.entity_path.startswith("/__properties"):
            continue
        if until is not None and not c.is_static:
            rb = c.to_record_batch()
            rb = rb.filter(pc.less_equal(rb.column(layout.EVAL_TIMELINE), until))
            if rb.num_rows == 0:
                continue
            kept += Chunk.from_record_batch(rb)
        else:
            kept.append(c)
    rr.send_chunks(kept, recording=rec)
    rec.flush()
    rec.disconnect()
    return dst


def screenshot(rrd: Path, png: Path) -> None:
    """Take one screenshot of the native viewer into png; check() says whether it worked."""
    png.unlink(missing_ok=True)
    env = {**os.environ, "RUST_LOG": "error"}  # no warning toasts over the views
    viewer = [sys.executable, "-m", "rerun", "--new", "--window-size", WINDOW,
              "--screenshot-to", str(png), str(rrd)]
    # the pointer starts mid-screen, where its hover card would cover the arena: park it on
    # the menu bar first (xdotool, when installed)
    script = ('command -v xdotool >/dev/null && (sleep 2; xdotool mousemove 1200 4; sleep 2; '
              'xdotool mousemove 1201 4) & exec "$@"')
    # the software-rendered viewer crashed once in CI (exit 245) on a recording that other
    # runs render fine, so a shot that leaves no file is retried
    for attempt in range(1, SHOT_ATTEMPTS + 1):
        proc = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", "sh", "-c",
                               script, "sh", *viewer], env=env, timeout=300,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if proc.returncode == 0 and png.is_file():
            return
        print(f"{png.name}: viewer exited {proc.returncode} (attempt {attempt} of "
              f"{SHOT_ATTEMPTS})", file=sys.stderr)


def screenshot_headless(rrd: Path, png: Path, at: int | None) -> None:
    """rerun >= 0.45: a headless viewer on ``rrd``, paused at ``at`` (None: the start), saves
    the screenshot itself; check() says whether it worked."""
    png.unlink(missing_ok=True)
    for attempt in range(1, SHOT_ATTEMPTS + 1):
        problem = _headless_shot(rrd, png, at)
        if problem is None and png.is_file():
            return
        print(f"{png.name}: {problem or 'no file written'} (attempt {attempt} of "
              f"{SHOT_ATTEMPTS})", file=sys.stderr)


def _headless_shot(rrd: Path, png: Path, at: int | None) -> str | None:
    port = viewer_control.free_port()
    cmd = view.viewer_command(rrd, control_port=port,
                              options=["--headless", "--window-size", WINDOW])
    env = {**os.environ, "RUST_LOG": "error"}  # no "headless viewer running" toast
    proc = subprocess.Popen(cmd, env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        if not viewer_control.place_cursor_within(port, at=at, timeout_s=120):
            return f"the viewer did not show {rrd.name} within 120 s"
        time.sleep(1.0)  # a frame or two drawn at the new time
        client = viewer_control.client_class()
        # a viewer that stalls could block the call for good: the shot is given up instead
        viewer_control.call_within(
            lambda: client.connect(viewer_control.url(port)).save_screenshot(str(png)), 60.0)
        return None
    except TimeoutError:
        return "the viewer did not save the screenshot within 60 s"
    except Exception as exc:  # the viewer crashed, or refused the call
        return f"{type(exc).__name__}: {exc}"
    finally:
        if view.end_viewer(proc):  # a Ctrl-C while the viewer was being ended
            raise KeyboardInterrupt


def check(png: Path) -> str | None:
    """Why the screenshot is no good, or None."""
    from PIL import Image

    if not png.is_file():
        return "missing"
    img = np.asarray(Image.open(png).convert("RGB"))
    if img.shape[0] < 1000 or img.shape[1] < 1600:
        return f"too small: {img.shape[1]} x {img.shape[0]}"
    if img.reshape(-1, 3).std(axis=0).max() < 5:
        return "one flat colour (nothing rendered)"
    return None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "screenshots"))
    ap.add_argument("--sweep", help="a sweep directory holding the map2 runs (skips planning)")
    ap.add_argument("--readme", action="store_true", help="also write docs/img/recording.png")
    args = ap.parse_args(argv)
    headless = not layout.blueprint_holds_play_state()
    if headless and viewer_control.client_class() is None:
        print(f"error: rerun-sdk {rr.__version__}: neither a blueprint play state nor a viewer "
              "control API to place the cursor (use 0.38-0.46)", file=sys.stderr)
        return 2
    if not headless and shutil.which("xvfb-run") is None:
        print("error: xvfb-run: not found (apt-get install xvfb mesa-vulkan-drivers)",
              file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sweep = Path(args.sweep) if args.sweep else plan_runs(out)
    runs = {r.name: r for r in view.find_runs(sweep)}
    nsga2, mopso = runs["map2_nsga2_seed0"], runs["map2_mopso_seed0"]
    geo = runs.get("map2_nsga2_seed0_geodesic")

    def bp(run: view.RecordedRun) -> object:
        return layout.blueprint(tuple(run.summary["arena_geometry"]["bounds"]),
                                   int(run.summary["evaluations"]), play_state="following")

    # name: (recording, the evaluations time it shows; None: where a file opens, its start)
    shots: dict[str, tuple[Path, int | None]] = {}
    with tempfile.TemporaryDirectory(prefix="boxpush-shots-") as tmp:
        t = Path(tmp)
        starts = step_starts(nsga2.recording)
        middle = starts[(len(starts) - 1) // 2]
        shots["nsga2_first"] = (nsga2.recording, None)  # as a file opens: paused at its start
        shots["nsga2_middle"] = (cut(nsga2.recording, t / "middle.rrd", middle, bp(nsga2)),
                                 middle)
        shots["nsga2_end"] = (cut(nsga2.recording, t / "end.rrd", None, bp(nsga2)), starts[-1])
        both = view.combine([mopso, nsga2], t / "both.rrd", recording_id="shot_view")
        shots["view_middle"] = (cut(both, t / "view_middle.rrd", middle,
                                    view.combined_blueprint([mopso, nsga2], "following")),
                                middle)
        if geo is not None:
            g_starts = step_starts(geo.recording)
            g_middle = g_starts[(len(g_starts) - 1) // 2]
            shots["geodesic_middle"] = (cut(geo.recording, t / "geo.rrd", g_middle, bp(geo)),
                                        g_middle)
        failed = 0
        for name, (rrd, at) in shots.items():
            png = out / f"{name}.png"
            if headless:
                screenshot_headless(rrd, png, at)
            else:
                screenshot(rrd, png)
            problem = check(png)
            print(f"{png}: {problem or 'ok'}")
            failed += problem is not None
    if args.readme and not failed:
        from PIL import Image

        src = out / ("geodesic_middle.png" if geo is not None else "nsga2_middle.png")
        img = Image.open(src)
        img = img.resize((img.width // 2, img.height // 2), Image.LANCZOS)
        dst = ROOT / "docs" / "img" / "recording.png"
        dst.parent.mkdir(parents=True, exist_ok=True)
        img.save(dst, optimize=True)
        print(f"wrote {dst}")
    print(json.dumps({"screenshots": len(shots), "failed": failed}))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
