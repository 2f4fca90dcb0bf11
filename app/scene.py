"""The live 3-D scene (viser): each run's path and its reference path, growing.

viser listens on loopback only, whatever OCS_HOST is: it has no authentication
of its own. The app relays it at /scene/ behind its own token check (see
app/api/scene.py), so on the local network the scene is reachable only through
the app. Coordinates: x downrange, z up, in metres; y is 0 (the vertical plane).
"""

from __future__ import annotations

import contextlib
import io
import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # (imported when the scene starts: viser takes a while to import)
    import viser

ROCKET = (214, 40, 57)
REFERENCE = (31, 95, 191)
UPDATES_PER_S = 30  # line-segment chunks sent per second while a run plays
PLAYBACK_SPEED = 10.0  # x real time, as the dashboard's stream
PLAYERS = 4  # runs drawn at once (a pool, not a thread per run)
MAX_WAITING = 16  # runs waiting for a player; beyond it a run is not animated
KEEP_RUNS = 20  # runs kept in the scene; the oldest goes when one more comes
# An impact label is about 6 km wide on a phone's view: labels of impacts closer than
# that are stacked (LABEL_ROWS heights, the newest on the next free one).
LABEL_NEAR_M = 6_000.0
LABEL_ROWS = 4
LABEL_Z_M, LABEL_STEP_M = 400.0, 1_100.0


def label_height(range_m: float, others: list[float]) -> float:
    """The height of a run's impact label: the next row above the labels of the kept
    runs that landed near it (cycling through LABEL_ROWS, so none climbs out of view)."""
    near = sum(1 for other in others if abs(other - range_m) < LABEL_NEAR_M)
    return LABEL_Z_M + LABEL_STEP_M * (near % LABEL_ROWS)


# The view: every viewer's frame is at least as wide as it is tall (MIN_ASPECT; the
# dashboard's #scene-frame in app/static/style.css), so one framing fits them all (a wider
# frame shows more ground at the sides). The labels are text of fixed pixel size: on
# a phone's 350 px view they take about a third of the half-width at the sides (the
# altitude labels, an impact label) and a sixth of the half-height (the legend, a
# label row): that share is left free around the flights.
FOV_RAD = np.deg2rad(75.0)
MIN_ASPECT = 1.0
LABEL_SHARE_X, LABEL_SHARE_Z = 0.35, 0.15
AXIS_LABELS_X_M = -300.0  # where the altitude labels end (they stand left of it)
LEGEND_Z_M = -2_000.0  # the legend's second line (it hangs below)


def fitted_view(flights: list[tuple[float, float]]) -> tuple[tuple, tuple]:
    """(look_at, position) of a side view holding every (range, apogee) in `flights`,
    the axes' labels, the legend and the impact labels' rows, at MIN_ASPECT."""
    ranges = [r for r, _ in flights]
    near = min([*ranges, AXIS_LABELS_X_M])  # (a strong tailwind lands behind the launcher)
    far = max([*ranges, 2_000.0])
    top = max([a for _, a in flights] + [LABEL_Z_M + (LABEL_ROWS - 1) * LABEL_STEP_M])
    cx, cz = (near + far) / 2, (LEGEND_Z_M + top) / 2
    half_w = (far - near) / 2 / (1 - LABEL_SHARE_X)
    half_h = (top - LEGEND_Z_M) / 2 / (1 - LABEL_SHARE_Z)
    tan = float(np.tan(FOV_RAD / 2))
    distance = max(half_w / (tan * MIN_ASPECT), half_h / tan)
    return (cx, 0.0, cz), (cx, -distance, cz)


class LiveScene:
    def __init__(self, port: int) -> None:
        self.port = port
        self.server: viser.ViserServer | None = None
        self._lock = threading.Lock()
        self._runs: list[int] = []
        # run: (its node, hidden or shown whole; its range; its apogee)
        self._held: dict[int, tuple] = {}
        self._players = ThreadPoolExecutor(max_workers=PLAYERS, thread_name_prefix="scene")
        self._waiting = 0
        self._stopping = threading.Event()
        self.updates_sent = 0

    def start(self) -> None:
        import viser

        # viser prints a banner on stdout even with verbose=False; stdout belongs to
        # the command (`ocsbench bench --json` prints JSON there).
        with contextlib.redirect_stdout(io.StringIO()):
            self.server = server = viser.ViserServer(
                host="127.0.0.1", port=self.port, verbose=False
            )
        scene = server.scene
        scene.set_up_direction("+z")
        # km-sized scene: the defaults (fade at 100 m, far plane ~1 km) would hide it.
        scene.add_grid(
            "/ground",
            width=40_000.0,
            height=20_000.0,
            plane="xy",
            cell_size=1_000.0,
            section_size=5_000.0,
            fade_distance=200_000.0,
            position=(15_000.0, 0.0, 0.0),
        )
        scene.add_icosphere("/launcher", radius=120.0, color=(40, 40, 40), position=(0, 0, 0))
        self._add_axes(scene)
        # The viewer's own panel (scene tree, settings, share) collapsed to a corner: the
        # view is the point, in the dashboard's frame and on a phone.
        server.gui.configure_theme(show_logo=False, show_share_button=False)
        server.gui.main_panel.minimize()
        # Hiding the button is not enough: any viewer can still ask for a public share
        # tunnel (ShareUrlRequest), which would bypass the app's token. Refused here.
        # (replaced on this instance on purpose: viser has no switch for it)
        server.request_share_url = _no_share_tunnel  # type: ignore[method-assign]
        camera = server.initial_camera
        camera.far = 500_000.0
        camera.fov = float(FOV_RAD)
        self._aim(camera, [(12_000.0, 3_600.0)])  # a Table 2 flight until a run is drawn

    @staticmethod
    def _add_axes(scene) -> None:
        """km along the range (every 5 km) and the altitude (every 2 km), the axes'
        names, and which colour is which path."""
        for km in range(5, 45, 5):
            scene.add_label(
                f"/axes/range/{km}",
                f"{km} km",
                position=(km * 1000.0, 0.0, -150.0),
                anchor="top-center",
            )
        for km in range(2, 16, 2):
            scene.add_label(
                f"/axes/altitude/{km}",
                f"{km} km",
                position=(AXIS_LABELS_X_M, 0.0, km * 1000.0),
                anchor="center-right",
            )
        axis = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 15_000.0]]], dtype=np.float32)
        scene.add_line_segments(
            "/axes/altitude/line", axis, (90, 90, 90), thickness=1.5, thickness_units="screen"
        )
        # Near the launcher, where every fitted view has them (a 10 km flight's frame
        # reaches about 12 km up and 25 km out).
        scene.add_label(
            "/axes/range/name", "range →", position=(1_000.0, 0.0, -700.0), anchor="top-left"
        )
        scene.add_label(
            "/axes/altitude/name",
            "altitude ↑",
            position=(AXIS_LABELS_X_M, 0.0, 1_000.0),
            anchor="center-right",
        )
        # Two short lines, not one long one: a phone's view is 390 px wide.
        scene.add_label(
            "/legend", "red: the rocket", position=(0.0, 0.0, LEGEND_Z_M + 600.0), anchor="top-left"
        )
        scene.add_label(
            "/legend-reference",
            "blue: the reference model (RM)",
            position=(0.0, 0.0, LEGEND_Z_M),
            anchor="top-left",
        )

    @staticmethod
    def _aim(camera, flights: list[tuple[float, float]]) -> None:
        """A side view of the flights' vertical plane, every path in the frame."""
        camera.look_at, camera.position = fitted_view(flights)

    def stop(self) -> None:
        """Stop the playbacks first (they stop at their next chunk), then the server."""
        self._stopping.set()
        self._players.shutdown(wait=True, cancel_futures=True)
        if self.server is not None:
            with contextlib.redirect_stdout(io.StringIO()):
                self.server.stop()
            self.server = None

    def _viser(self) -> viser.ViserServer:
        """The viser server, while the scene runs (started and not stopped)."""
        server = self.server
        if server is None:
            raise RuntimeError("the live scene is not running")
        return server

    def clear(self) -> None:
        with self._lock:
            for run_id in self._runs:
                self._viser().scene.remove_by_name(f"/runs/{run_id}")
            self._runs.clear()
            self._held.clear()

    def runs(self) -> list[dict]:
        """The runs in the scene, oldest first: id, impact range, whether shown."""
        with self._lock:
            return [
                {"id": r, "range_m": self._held[r][1], "visible": self._held[r][0].visible}
                for r in self._runs
            ]

    def show(self, run_id: int, visible: bool) -> bool:
        """Show or hide run `run_id` (its paths, impacts and label) for every viewer;
        False when the scene does not hold it."""
        with self._lock:
            if run_id not in self._held:
                return False
            self._held[run_id][0].visible = visible
            return True

    def _forget(self, run_id: int) -> None:
        self._held.pop(run_id, None)
        self._viser().scene.remove_by_name(f"/runs/{run_id}")

    def play(self, run_id: int, series: dict[str, list[float]]) -> Future | None:
        """Draw a run growing at PLAYBACK_SPEED, in chunks, on one of PLAYERS; the
        last KEEP_RUNS runs stay. With MAX_WAITING runs waiting already, the run is
        not drawn (None): a burst of runs cannot pile up threads or memory."""
        with self._lock:
            if self._waiting >= MAX_WAITING or self._stopping.is_set():
                return None
            self._waiting += 1
        try:
            return self._players.submit(self._play, run_id, series)
        except RuntimeError:  # shut down meanwhile
            return None

    def _play(self, run_id: int, series: dict[str, list[float]]) -> None:
        with self._lock:
            self._waiting -= 1
        scene = self.server.scene if self.server is not None else None
        if scene is None or self._stopping.is_set():
            return
        with self._lock:
            # One node holds the run: hiding it hides its paths, impacts and label.
            node = scene.add_frame(f"/runs/{run_id}", show_axes=False)
            self._held[run_id] = (node, float(series["x"][-1]), float(np.max(series["y"])))
            self._runs.append(run_id)
            while len(self._runs) > KEEP_RUNS:
                self._forget(self._runs.pop(0))
            # (a hidden run is not in the view: it does not widen the framing)
            flights = [
                self._held[r][1:]
                for r in self._runs
                if r in self._held and (r == run_id or self._held[r][0].visible)
            ]
        t = np.asarray(series["t"])
        paths = {
            "rocket": (np.stack([series["x"], np.zeros(len(t)), series["y"]], axis=1), ROCKET),
            "reference": (
                np.stack([series["x_reference"], np.zeros(len(t)), series["y_reference"]], axis=1),
                REFERENCE,
            ),
        }
        # Everyone watching (and whoever comes next) sees this flight whole, as it grows,
        # and the earlier ones kept in the scene.
        self._aim(self._viser().initial_camera, flights)
        for client in self._viser().get_clients().values():
            self._aim(client.camera, flights)
        duration = (t[-1] - t[0]) / PLAYBACK_SPEED
        chunks = max(1, int(duration * UPDATES_PER_S))
        edges = np.linspace(0, len(t) - 1, chunks + 1).astype(int)
        start = time.monotonic()
        for k in range(chunks):
            if self._stopping.is_set() or run_id not in self._runs:
                return  # stopping, or pushed out of the scene by newer runs meanwhile
            a, b = edges[k], edges[k + 1]
            if b <= a:
                continue
            with self._lock:  # (not while newer runs push this one out of the scene)
                if run_id not in self._runs:
                    return
                self._draw_chunk(scene, run_id, paths, k, a, b)
            self.updates_sent += 1
            delay = start + (k + 1) / UPDATES_PER_S - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        with self._lock:
            if run_id not in self._runs:
                return
            for name, (points, color) in paths.items():
                # Played: its chunks become one node. 20 kept runs were 7,400 chunk
                # nodes (and as many messages kept for every new viewer): +70 MB RSS.
                scene.remove_by_name(f"/runs/{run_id}/{name}/growing")
                scene.add_line_segments(
                    f"/runs/{run_id}/{name}/path",
                    _segments(points, 0, len(points) - 1),
                    color,
                    thickness=4.0,
                    thickness_units="screen",
                )
                scene.add_icosphere(
                    f"/runs/{run_id}/{name}/impact",
                    radius=80.0,
                    color=color,
                    position=tuple(points[-1]),
                )
            impact = paths["rocket"][0][-1]
            others = [self._held[r][1] for r in self._runs if r != run_id and r in self._held]
            z = label_height(float(impact[0]), others)
            scene.add_label(
                f"/runs/{run_id}/label",
                f"run {run_id}: {impact[0]:,.0f} m",
                position=(impact[0], 0.0, z),
                anchor="bottom-center",
            )

    @staticmethod
    def _draw_chunk(scene, run_id, paths, k, a, b) -> None:
        for name, (points, color) in paths.items():
            # Only the new part: segments a..b, so no frame resends the whole path.
            scene.add_line_segments(
                f"/runs/{run_id}/{name}/growing/{k:04d}",
                _segments(points, a, b),
                color,
                thickness=4.0,
                thickness_units="screen",
            )


def _no_share_tunnel(*args, **kwargs) -> None:
    """viser's public share tunnel: never opened (it would skip the app's token)."""
    return None


def _segments(points: np.ndarray, a: int, b: int) -> np.ndarray:
    """The path's segments from point a to point b, as viser draws them."""
    return np.stack([points[a:b], points[a + 1 : b + 1]], axis=1).astype(np.float32)
