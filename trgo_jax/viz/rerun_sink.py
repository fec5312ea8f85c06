"""Stream evolution progress to Rerun: fronts, curves, terrain mesh, best-gait trajectory.

Host-side only (numpy in, Rerun out); call it from the sweep between generations, never from
jitted code. Rerun batches and encodes on its own thread, so a ``log_generation`` call costs
about a millisecond (``docs/rerun.md`` has the measurement).

Entity layout, for a cell path ``TERRAIN/ALGORITHM/STRATEGY/sSEED`` (see ``cell_path``):

- ``fronts/<cell>/population`` Points2D of the population's objectives, dim;
  ``fronts/<cell>/front`` the first non-dominated front, bright; both on the ``generation``
  timeline. As in the paper's figures (and ``viz.plots``) x = f2 = St, y = f1 = 1/Wv: a point
  is ``(F[i, 1], F[i, 0])``, raw values. ``fronts/<TERRAIN>`` carries a per-generation transform
  that gives the terrain's objectives a square aspect with y pointing up (Rerun's 2-D views
  point y down and keep a 1:1 aspect).
  Rows with an objective >= ``penalty`` (failed gaits) or non-finite are not drawn.
- ``curves/<metric>/<cell>`` one Scalars series per metric and cell (e.g. ``f1_mean``,
  ``f2_mean``, ``hv``, ``success_rate``) on the ``generation`` timeline; metric first, so that
  one time-series view per metric holds every cell (``/curves/<metric>/**``).
- ``world/<TERRAIN>/terrain`` the terrain as a static Mesh3D (world frame, z up, metres,
  z = ``Terrain.heights`` as in ``trgo_jax.robots.hexapod.build_model``); ``world/<cell>/trajectory`` the best
  gait's torso path as a LineStrips3D; ``world/<cell>/torso`` its pose (Transform3D + a torso-sized box) on the
  ``sim_time`` timeline (seconds of simulated time: pick that timeline to play the gait).

The first path component of a cell is its terrain key: the mesh is logged once per key, and
the blueprint has one front tab and one 3-D tab per key.
"""

from __future__ import annotations

import math
import sys
import threading
import uuid
import zlib
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from trgo_jax.objectives import DEFAULT_PENALTY
from trgo_jax.pareto import first_front
from trgo_jax.viz.rerun_mode import ViewerUnavailable, display_missing, parse_mode

APPLICATION_ID = "trgo_jax"
CURVES = ("f1_mean", "f2_mean", "hv", "hypervolume", "success_rate")
"""Metrics that get a time-series view in the blueprint, when logged (others are logged too)."""
TORSO_HALF_SIZES = (0.36, 0.21, 0.05)
"""Half extents of the torso box drawn at the pose, m (the hexapod's: 0.72 x 0.42 x 0.10)."""
STRATEGY_COLORS = {"random": (230, 75, 60), "platdata": (130, 130, 130), "trgo": (50, 170, 80)}
"""viz.plots' red / black / green, with PlatData grey (visible on light and dark themes)."""
CLOSE_TIMEOUT_S = 10.0
"""Longest wait for a viewer or server to take what is still buffered when the sink closes."""


def cell_path(terrain: str, algorithm: str, strategy: str, seed: int) -> str:
    """Entity sub-path of one sweep cell: ``TERRAIN/ALGORITHM/STRATEGY/sSEED`` (the sweep's
    cell id with ``/`` for ``__``; source runs use strategy ``source``)."""
    return f"{terrain}/{algorithm}/{strategy}/s{int(seed)}"


def _color(path: str) -> tuple[int, int, int]:
    for part in path.split("/"):
        if part in STRATEGY_COLORS:
            return STRATEGY_COLORS[part]
    h = zlib.crc32(path.encode())  # a stable colour for other names
    return (80 + h % 160, 80 + (h >> 8) % 160, 80 + (h >> 16) % 160)


class RerunSink:
    """Rerun logger for a sweep. ``open(mode)`` first; with mode ``off`` every call is a no-op.

    penalty: objective rows with any value >= penalty (failed gaits) are left out of the 2-D
    fronts so that they do not squash the plot (None: draw all finite rows); pass the
    evaluator's (``Evaluator.penalty``) when it is not the default
    ``objectives.DEFAULT_PENALTY``. Curves log whatever metrics are passed.
    """

    def __init__(self, application_id: str = APPLICATION_ID, recording_id: str | None = None,
                 penalty: float | None = DEFAULT_PENALTY):
        self.application_id = application_id
        self.recording_id = recording_id or uuid.uuid4().hex
        self.penalty = penalty
        self.rec: rr.RecordingStream | None = None
        self.mode = "off"
        self._terrains: dict[str, str] = {}   # terrain key -> terrain name
        self._front_scale: set[str] = set()   # terrain keys with fronts logged
        self._front_box: dict = {}            # (terrain key, generation) -> objective bounds
        self._series: set[str] = set()        # curve entities with a SeriesLines style
        self._metrics: list[str] = []         # metric names seen, in order
        self._blueprint_sent = None           # layout last sent automatically, or True

    @property
    def enabled(self) -> bool:
        return self.rec is not None

    def open(self, mode: str = "off") -> RerunSink:
        kind, arg = parse_mode(mode)
        self.close()
        self.mode = mode
        if kind == "off":
            return self
        if kind == "spawn" and display_missing():
            raise ViewerUnavailable(f"{display_missing()}, so no viewer window can open; record to a file "
                                    "instead with save:PATH (e.g. --rerun save:run.rrd) and open it where there "
                                    "is a display (rerun run.rrd)")
        rec = rr.RecordingStream(self.application_id, recording_id=self.recording_id)
        if kind == "spawn":
            try:
                rec.spawn()
            except RuntimeError as err:  # no viewer executable on PATH, say
                raise ViewerUnavailable(f"the viewer could not be started ({str(err).strip().splitlines()[0]}); "
                                        "use save:PATH to record to a file instead") from None
        elif kind == "save":
            path = Path(arg).expanduser()
            path.parent.mkdir(parents=True, exist_ok=True)
            rec.save(path)
        else:
            rec.connect_grpc(arg)
        self.rec = rec
        return self

    def __enter__(self) -> RerunSink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- logging ----------------------------------------------------------------------------

    def log_terrain(self, cell: str, terrain) -> None:
        """Static mesh of ``terrain`` (a ``trgo_jax.terrains.Terrain``) under the cell's
        terrain key, once per key."""
        if self.rec is None:
            return
        key = cell.split("/")[0]
        if self._terrains.get(key) == terrain.name:
            return
        self._terrains[key] = terrain.name
        self.rec.log(f"world/{key}/terrain", terrain_mesh(terrain), static=True)
        self._refresh_blueprint()

    def log_generation(self, cell: str, gen: int, F, rank0_mask, metrics: dict | None = None,
                       ref=None) -> None:
        """One generation of one cell.

        F: (N, 2) objectives (f1, f2), minimised, or None to log only the metrics.
        rank0_mask: (N,) bool, the first front; None: computed here (``first_front``).
        metrics: name -> scalar, each logged as ``curves/<name>/<cell>``.
        ref: (2,) optional (f1, f2) reference point (the hypervolume's): the front plot's
        scale when a generation has nothing to draw.
        """
        if self.rec is None:
            return
        rec, rgb = self.rec, _color(cell)
        rec.set_time("generation", sequence=int(gen))
        if F is not None:
            F = np.asarray(F, np.float64)
            mask = first_front(F) if rank0_mask is None else np.asarray(rank0_mask, bool)
            self._log_front(cell, int(gen), F, mask, ref, rgb)
        for name, value in (metrics or {}).items():
            v = float(value)
            if name not in self._metrics:
                self._metrics.append(name)
            ent = f"curves/{name}/{cell}"
            if ent not in self._series:
                self._series.add(ent)
                rec.log(ent, rr.SeriesLines(colors=[rgb], names=[f"{cell} {name}"]), static=True)
            if math.isfinite(v):
                rec.log(ent, rr.Scalars(v))
        rec.reset_time()
        self._refresh_blueprint()

    def _log_front(self, cell: str, gen: int, F: np.ndarray, mask: np.ndarray, ref, rgb) -> None:
        if F.ndim != 2 or F.shape[1] != 2 or mask.shape != (F.shape[0],):
            raise ValueError(f"log_generation wants F (N, 2) and rank0_mask (N,), "
                             f"got {F.shape} and {mask.shape}")
        shown = np.isfinite(F).all(axis=1)
        if self.penalty is not None:
            shown &= (F < self.penalty).all(axis=1)
        key = cell.split("/")[0]
        self._front_scale.add(key)
        self._log_front_frame(key, gen, F[shown], ref)
        pale = tuple(int(0.5 * v + 80) for v in rgb)  # readable on light and dark themes
        self.rec.log(f"fronts/{cell}/population", rr.Points2D(
            F[shown & ~mask][:, ::-1], colors=[pale], radii=rr.Radius.ui_points(2.5)))
        self.rec.log(f"fronts/{cell}/front", rr.Points2D(
            F[shown & mask][:, ::-1], colors=[rgb], radii=rr.Radius.ui_points(4.5)))

    def log_trajectory(self, cell: str, positions, quats, dt: float, gen: int | None = None) -> None:
        """The best gait's torso path and pose.

        positions: (T, 3) world metres; quats: (T, 4) unit quaternions, w x y z (MuJoCo order);
        dt: seconds between samples. The line strip is static, or on the ``generation``
        timeline at ``gen`` when given; the pose is on ``sim_time`` (seconds).
        """
        if self.rec is None:
            return
        P = np.asarray(positions, np.float64)
        Q = np.asarray(quats, np.float64)
        if P.ndim != 2 or P.shape[1] != 3 or Q.shape != (P.shape[0], 4):
            raise ValueError(f"log_trajectory wants positions (T, 3) and quats (T, 4), "
                             f"got {P.shape} and {Q.shape}")
        ok = np.isfinite(P).all(axis=1) & np.isfinite(Q).all(axis=1)
        P, Q = P[ok], Q[ok]
        t = np.flatnonzero(ok) * float(dt)
        rec, rgb = self.rec, _color(cell)
        strip = rr.LineStrips3D([P], colors=[rgb], radii=rr.Radius.ui_points(2.0))
        if gen is None:
            rec.log(f"world/{cell}/trajectory", strip, static=True)
        else:
            rec.set_time("generation", sequence=int(gen))
            rec.log(f"world/{cell}/trajectory", strip)
            rec.reset_time()
        # The box lives on sim_time only, so that it never shows unposed on other timelines.
        rec.set_time("sim_time", duration=float(t[0]) if len(t) else 0.0)
        rec.log(f"world/{cell}/torso", rr.Boxes3D(half_sizes=[TORSO_HALF_SIZES], colors=[rgb],
                                                  fill_mode="solid"))
        rec.reset_time()
        rec.send_columns(f"world/{cell}/torso", indexes=[rr.TimeColumn("sim_time", duration=t)],
                         columns=rr.Transform3D.columns(translation=P, quaternion=Q[:, [1, 2, 3, 0]]))

    def _log_front_frame(self, key: str, gen: int, F: np.ndarray, ref) -> None:
        """Transform at ``fronts/<key>`` for this generation that gives (St, 1/Wv) a square
        aspect, y up: each axis divided by its spread over every cell of the terrain logged at
        this generation so far (fronts shrink by orders of magnitude during a run, so one fixed
        scale would flatten the late ones). The viewer fits its bounds to the points."""
        lo, hi = self._front_box.get((key, gen), (np.full(2, np.inf), np.full(2, -np.inf)))
        if len(F):
            lo, hi = np.minimum(lo, F.min(axis=0)), np.maximum(hi, F.max(axis=0))
        self._front_box[key, gen] = (lo, hi)
        span = hi - lo
        fallback = np.asarray(ref, np.float64) if ref is not None else np.ones(2)
        span = np.where(np.isfinite(span) & (span > 0), span, fallback)[::-1]
        self.rec.log(f"fronts/{key}", rr.Transform3D(scale=[1 / span[0], -1 / span[1], 1.0]))

    # --- layout -----------------------------------------------------------------------------

    def _layout(self) -> tuple[tuple[str, ...], tuple[str, ...]]:
        keys = list(self._terrains) + [k for k in self._front_scale if k not in self._terrains]
        curves = [c for c in CURVES if c in self._metrics] or self._metrics[:4]
        return tuple(keys), tuple(curves)

    def blueprint(self, terrains=None, curves=None) -> rrb.Blueprint:
        """Fronts | curves | 3-D scene side by side; one tab per terrain key for fronts and
        scene, one time-series view per metric (all cells, one line each)."""
        seen_terrains, seen_curves = self._layout()
        terrains = list(terrains or seen_terrains or ["E0"])
        curves = list(curves or seen_curves or ("f1_mean", "f2_mean", "hv", "success_rate"))
        # Origin /fronts (not /fronts/<key>): the per-terrain scaling transform sits at
        # /fronts/<key>, and a view's origin frame ignores its own transform.
        # The newest terrain's tabs are active: a live sweep shows the terrain it is on.
        fronts = rrb.Tabs(*[rrb.Spatial2DView(origin="/fronts", contents=f"/fronts/{k}/**",
                                              name=f"front {k}: x St, y 1/Wv") for k in terrains],
                          name="fronts", active_tab=len(terrains) - 1)
        # One legend (the first view's) names the cells; colours follow the strategy.
        series = rrb.Vertical(*[rrb.TimeSeriesView(origin=f"/curves/{m}", name=m,
                                                   plot_legend=rrb.PlotLegend(visible=i == 0))
                                for i, m in enumerate(curves)], name="curves")
        scene = rrb.Tabs(*[rrb.Spatial3DView(
            origin=f"/world/{k}", name=f"scene {k}",
            eye_controls=rrb.EyeControls3D(position=[-0.7, -1.9, 1.1], look_target=[0.4, 0, 0.1],
                                           eye_up=[0, 0, 1])) for k in terrains],
                         name="scene", active_tab=len(terrains) - 1)
        return rrb.Blueprint(rrb.Horizontal(fronts, series, scene, column_shares=[1, 1, 1.2]),
                             rrb.TimePanel(timeline="generation"), collapse_panels=True)

    def send_blueprint(self, terrains=None, curves=None) -> None:
        """Send the default layout. With terrain keys and metric names given, that layout;
        without, the layout of what has been logged so far, sent again (made active) whenever a
        new terrain key or plotted metric appears, so that it can be called before logging."""
        if self.rec is None:
            return
        if terrains is None and curves is None:
            self._blueprint_sent = self._layout()
        else:
            self._blueprint_sent = True
        self.rec.send_blueprint(self.blueprint(terrains, curves))

    def _refresh_blueprint(self) -> None:
        if isinstance(self._blueprint_sent, tuple) and self._layout() != self._blueprint_sent:
            self.send_blueprint()

    def close(self, timeout_s: float = CLOSE_TIMEOUT_S) -> bool:
        """Send the blueprint if it was never sent, flush, and finish the file or stream, waiting
        at most ``timeout_s`` for a viewer or server that does not take the data (what is left
        is dropped, with a line on stderr). Returns whether everything was delivered."""
        if self.rec is None:
            return True
        rec, self.rec = self.rec, None
        if self._blueprint_sent is None:
            self._blueprint_sent = True
            rec.send_blueprint(self.blueprint())
        outcome: list = []

        def finish():
            try:
                rec.flush(timeout_sec=timeout_s)
                outcome.append(None)
            except Exception as err:  # noqa: BLE001 - reported below
                outcome.append(err)
            try:
                rec.disconnect()
            except Exception:  # noqa: BLE001 - nothing more to deliver
                pass

        # in a daemon thread: a sink that never drains must not keep the caller (or the
        # process, at exit) waiting, and the caller's signal handlers keep running meanwhile
        worker = threading.Thread(target=finish, name="rerun-close", daemon=True)
        worker.start()
        worker.join(timeout_s + 2.0)
        if outcome and outcome[0] is None:
            return True
        why = f"{type(outcome[0]).__name__}: {outcome[0]}" if outcome else "timed out"
        print(f"rerun {self.mode}: the recording was not delivered within {timeout_s:g} s ({why}); "
              "what was not sent is dropped", file=sys.stderr)
        return False


def terrain_mesh(terrain) -> rr.Mesh3D:
    """The heightfield as a triangle mesh in world coordinates (z = heights), two
    triangles per cell (MuJoCo's split may differ), coloured by height."""
    h = np.asarray(terrain.heights, np.float64)
    n_r, n_c = h.shape
    g = np.linspace(-terrain.half_size, terrain.half_size, h.shape[0])
    X, Y = np.meshgrid(g, g)  # heights[r, c] at (x = g[c], y = g[r])
    verts = np.column_stack([X.ravel(), Y.ravel(), h.ravel()])
    idx = np.arange(n_r * n_c).reshape(n_r, n_c)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    tris = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3),
                           np.stack([a, d, c], -1).reshape(-1, 3)])
    gy, gx = np.gradient(h, g, g)
    normals = np.column_stack([-gx.ravel(), -gy.ravel(), np.ones(h.size)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    span = max(float(h.max() - h.min()), 1e-9)
    s = ((h - h.min()) / span).ravel()[:, None]
    low, high = np.array([70, 110, 60]), np.array([200, 185, 140])  # grass to sand
    colors = (low + s * (high - low)).astype(np.uint8)
    return rr.Mesh3D(vertex_positions=verts, triangle_indices=tris, vertex_normals=normals,
                     vertex_colors=colors)
