"""Cloth physics on NVIDIA's ``newton`` engine (VBD solver with self-contact), on the CPU.

This is the only module that imports the engine (``pip install garment-perception[sim]``).
It drives a cloth mesh with kinematic grippers: each gripper holds a small patch of
vertices rigidly (one pinned vertex would stretch the cloth into a spike) and moves at a
bounded speed (fast motions plough through the layers). World frame: metres, z up,
gravity -z, optional table (ground plane) at z = 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from garment_perception.errors import MissingDependencyError, SimulationError
from garment_perception.sim.scene import Material

try:  # the engine is an optional extra
    import warp as wp

    wp.config.quiet = True
    if hasattr(wp, "LOG_WARNING"):  # no "Module ... load took ... ms" line per kernel
        wp.config.log_level = wp.LOG_WARNING
    import newton
    from newton import ParticleFlags
except ImportError as exc:  # pragma: no cover - exercised by the no-extra test
    raise MissingDependencyError(
        "cloth simulation needs the optional physics engine: "
        "pip install 'garment-perception[sim]'") from exc

GRIP_STIFFENING = 3.0

__all__ = ["Material", "ClothSimulation", "edge_strain", "mesh_edges", "warm_up"]


def mesh_edges(triangles) -> np.ndarray:
    """Return the unique undirected edges of a triangle mesh, (E, 2) int64, sorted."""
    t = np.asarray(triangles, dtype=np.int64)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    return np.unique(e, axis=0)


def edge_strain(rest_vertices, vertices, edges) -> np.ndarray:
    """Relative change of each edge's length, ``|e| / |e_rest| - 1`` (0 = unstretched)."""
    rest = np.asarray(rest_vertices, dtype=np.float64)
    now = np.asarray(vertices, dtype=np.float64)
    lr = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    ln = np.linalg.norm(now[edges[:, 0]] - now[edges[:, 1]], axis=1)
    return ln / lr - 1.0


@dataclass
class _Gripper:
    vertices: np.ndarray  # indices held
    offsets: np.ndarray  # their positions relative to the gripper point
    position: np.ndarray  # (3,) gripper point


class ClothSimulation:
    """A cloth mesh under gravity, held and moved by kinematic grippers.

    Parameters
    ----------
    vertices : array_like of shape (V, 3)
        The rest shape (the flat pattern) in metres; also the start unless ``start``.
    triangles : array_like of shape (T, 3), int
        The mesh.
    material : Material, optional
        Cloth parameters (default: ``Material()``).
    start : array_like of shape (V, 3), optional
        Initial positions (a crumpled or folded placement of the same cloth).
    table : bool
        Add a ground plane at z = 0. It can be taken away later (``table_contact``).
    fps, substeps, iterations : int
        Frame rate of the recorded motion, solver substeps per frame and VBD iterations
        per substep. With fewer than 50 iterations per frame the free corners of a
        hanging towel kept flapping (VBD had not converged); 10 x 5 settles them.
    thickness : float
        Contact thickness of the cloth in metres (self-contact radius).
    strain_limit : float
        Any edge stretched more than this (0.25 = 25 %), apart from the edges at a
        gripper's pinch, stops the simulation with a
        :class:`~garment_perception.errors.SimulationError`: the mesh has torn or exploded.

    Notes
    -----
    Cost per iteration is O(V + T) plus the self-contact queries (a BVH, O(V log V)),
    and layers in contact add to it: on one CPU core a 200-vertex towel takes about
    0.05-0.1 s per frame, a 340-vertex two-panel garment 0.25 s. Meshes are kept coarse
    (3.5 cm towels, 5 cm garments).
    """

    def __init__(self, vertices, triangles, material: Material | None = None, *,
                 start=None, table: bool = False, fps: int = 60, substeps: int = 10,
                 iterations: int = 5,
                 thickness: float = 0.004, strain_limit: float = 0.25):
        verts = np.asarray(vertices, dtype=np.float64)
        tris = np.asarray(triangles, dtype=np.int64)
        material = material or Material()
        self.material = material
        self.strain_limit = strain_limit
        self.triangles = tris
        self.rest = verts.copy()
        self.edges = mesh_edges(tris)
        self.frame_dt = 1.0 / fps
        self.substeps = substeps
        self.time = 0.0
        self.timings = {"build": 0.0, "simulate": 0.0}
        t0 = time.perf_counter()
        builder = newton.ModelBuilder()
        if table:
            builder.add_ground_plane()
        builder.add_cloth_mesh(
            pos=wp.vec3(0.0, 0.0, 0.0), rot=wp.quat_identity(), scale=1.0,
            vel=wp.vec3(0.0, 0.0, 0.0), vertices=[wp.vec3(*p) for p in verts],
            indices=tris.ravel().tolist(), density=material.density,
            tri_ke=material.stretch, tri_ka=material.stretch, tri_kd=material.damping,
            edge_ke=material.bending, edge_kd=0.0, particle_radius=thickness)
        builder.color(include_bending=True)
        self.model = builder.finalize(device="cpu")
        # stiff, barely damped contact: with the example's damping (kd = 100) layers kept
        # sliding for seconds after the grippers stopped
        self.model.soft_contact_ke = 1.0e3
        self.model.soft_contact_kd = 1.0e-3
        self.model.soft_contact_mu = material.friction
        self.solver = newton.solvers.SolverVBD(
            model=self.model, iterations=iterations, particle_enable_self_contact=True,
            particle_self_contact_margin=thickness, particle_self_contact_gap=thickness,
            # Self-contact detection stays at the default (every iteration): detecting
            # once per substep was 25 % faster but froze vertices in contact, and a
            # gripper moving among layers then tore the cloth beside it
            deterministic=wp.DeterministicMode.RUN_TO_RUN)
        self._state, self._next = self.model.state(), self.model.state()
        if start is not None:
            begin = np.asarray(start, dtype=np.float32)
            if begin.shape != verts.shape:
                raise ValueError(f"start must have shape {verts.shape}, got {begin.shape}")
            self._state.particle_q.assign(begin)
            self._next.particle_q.assign(begin)
        self._control = self.model.control()
        self._table = table
        #: Whether the cloth collides with the table (set False once it hangs clear of
        #: it: the contact query costs time every substep).
        self.table_contact = table
        if table:
            self._pipeline = newton.CollisionPipeline(self.model)
            self._contacts = self._pipeline.contacts()
        self._flags = self.model.particle_flags.numpy().copy()
        self._tri_materials = self.model.tri_materials.numpy().copy()
        self.grippers: dict[str, _Gripper] = {}
        self.timings["build"] = time.perf_counter() - t0

    # -- state -------------------------------------------------------------------------
    @property
    def positions(self) -> np.ndarray:
        """Current vertex positions, a (V, 3) float64 copy."""
        return self._state.particle_q.numpy().astype(np.float64)

    @property
    def velocities(self) -> np.ndarray:
        """Current vertex velocities, a (V, 3) float64 copy."""
        return self._state.particle_qd.numpy().astype(np.float64)

    def max_strain(self, *, away_from_grippers: bool = False) -> float:
        """Largest edge stretch now (0.05 = an edge 5 % longer than at rest).

        Compression is left out: cloth takes it by buckling, and a coarse mesh shows that
        as short edges.

        Parameters
        ----------
        away_from_grippers : bool
            Leave out the edges of held vertices. A pinch is a point load: the edges
            at it stretch however the cloth is modelled (on a finer mesh, more).
        """
        strain = edge_strain(self.rest, self.positions, self.edges)
        if away_from_grippers and self.grippers:
            held = np.zeros(len(self.rest), dtype=bool)
            for g in self.grippers.values():
                held[g.vertices] = True
            strain = strain[~held[self.edges].any(axis=1)]
        return float(max(0.0, strain.max(initial=0.0)))

    # -- grippers ----------------------------------------------------------------------
    def grasp(self, name: str, point, *, radius: float = 0.05) -> np.ndarray:
        """Close a gripper on the cloth at ``point``: hold every vertex within ``radius``.

        Parameters
        ----------
        name : str
            The gripper's name (a new grasp under the same name replaces the old one).
        point : array_like of shape (3,)
            Where the gripper closes, metres; the nearest vertex is always held.
        radius : float
            Patch radius in metres, measured on the flat cloth around the nearest vertex.

        Returns
        -------
        ndarray of int
            The vertices held.
        """
        if name in self.grippers:
            self.release(name)
        q = self.positions
        p = np.asarray(point, dtype=np.float64)
        nearest = int(np.argmin(np.linalg.norm(q - p, axis=1)))
        # the patch is a disc on the flat cloth: grasping one layer, never a vertex of
        # another layer that happens to touch it (holding both rigidly tears them)
        on_pattern = np.linalg.norm(self.rest - self.rest[nearest], axis=1)
        held = np.union1d(np.flatnonzero(on_pattern <= radius), [nearest])
        self.grippers[name] = _Gripper(held, q[held] - p, p.copy())
        self._set_active(held, False)
        self._stiffen_grasps()
        return held

    def release(self, name: str) -> None:
        """Open a gripper; its vertices move freely again."""
        gripper = self.grippers.pop(name)
        still_held = set().union(*(g.vertices for g in self.grippers.values()))
        free = np.array([v for v in gripper.vertices if v not in still_held], dtype=np.int64)
        self._set_active(free, True)
        self._stiffen_grasps()

    def _stiffen_grasps(self) -> None:
        # Fabric bunched between the fingers carries the load over a width; a kinematic
        # vertex alone puts it on its few edges, which stretch into a spike. The
        # triangles within two rings of a held vertex are made three times stiffer.
        near = np.zeros(len(self.rest), dtype=bool)
        for g in self.grippers.values():
            near[g.vertices] = True
        for _ in range(2):
            near[self.triangles[near[self.triangles].any(axis=1)].ravel()] = True
        touched = near[self.triangles].any(axis=1)
        materials = self._tri_materials.copy()
        materials[touched, :2] *= GRIP_STIFFENING
        self.model.tri_materials.assign(materials)

    def _set_active(self, vertices, active: bool) -> None:
        bit = int(ParticleFlags.ACTIVE)
        if active:
            self._flags[vertices] |= bit
        else:
            self._flags[vertices] &= ~bit
        self.model.particle_flags.assign(self._flags)

    # -- motion ------------------------------------------------------------------------
    def step(self, velocities: dict[str, np.ndarray] | None = None,
             air_damping: float | None = None) -> None:
        """Advance one frame, moving each named gripper at a constant velocity (m/s)."""
        t0 = time.perf_counter()
        dt = self.frame_dt / self.substeps
        decay = np.exp(-(self.material.air_damping if air_damping is None else air_damping) * dt)
        velocities = velocities or {}
        for _ in range(self.substeps):
            q = self._state.particle_q.numpy()
            qd = self._state.particle_qd.numpy()
            qd *= decay
            for name, g in self.grippers.items():
                vel = np.asarray(velocities.get(name, (0.0, 0.0, 0.0)), dtype=np.float64)
                g.position = g.position + vel * dt
                q[g.vertices] = g.position + g.offsets
                qd[g.vertices] = vel
            self._state.clear_forces()
            contacts = None
            if self._table and self.table_contact:
                self._pipeline.collide(self._state, self._contacts)
                contacts = self._contacts
            self.solver.step(self._state, self._next, self._control, contacts, dt)
            self._state, self._next = self._next, self._state
        self.time += self.frame_dt
        self.timings["simulate"] += time.perf_counter() - t0
        self._check()

    def move(self, targets: dict[str, np.ndarray], *, speed: float = 0.4,
             air_damping: float | None = None) -> int:
        """Move grippers in straight lines to target points at ``speed`` m/s, together.

        Parameters
        ----------
        targets : dict of str to array_like
            Gripper name to its end point.
        speed : float
            Mean speed, m/s.
        air_damping : float, optional
            Damping rate, 1/s, while moving (default: the material's).

        Returns
        -------
        int
            Frames simulated.
        """
        starts = {n: self.grippers[n].position.copy() for n in targets}
        span = max(np.linalg.norm(np.asarray(t) - starts[n]) for n, t in targets.items())
        frames = max(1, int(np.ceil(span / speed / self.frame_dt)))
        # a cosine speed profile: starting or stopping at once jerks the cloth (a strain
        # spike at the patch border); mean speed ``speed``, peak pi/2 times that
        ease = (1 - np.cos(np.pi * np.arange(frames + 1) / frames)) / 2
        for k in range(frames):
            frac = (ease[k + 1] - ease[k]) / self.frame_dt
            self.step({n: (np.asarray(t, dtype=np.float64) - starts[n]) * frac
                       for n, t in targets.items()}, air_damping=air_damping)
        for n, t in targets.items():  # land exactly, whatever the rounding
            self.grippers[n].position = np.asarray(t, dtype=np.float64)
        return frames

    def run(self, seconds: float, *, air_damping: float | None = None) -> None:
        """Simulate ``seconds`` with the grippers still (optionally with other damping)."""
        for _ in range(int(np.ceil(seconds / self.frame_dt))):
            self.step(air_damping=air_damping)

    def settle(self, *, max_seconds: float = 6.0, tolerance: float = 0.005,
               air_damping: float = 4.0, min_seconds: float = 0.5) -> float:
        """Let the cloth come to rest under stronger damping (quasi-static relaxation).

        Parameters
        ----------
        max_seconds : float
            Simulated time after which the cloth counts as not settled.
        tolerance : float
            Rest means no vertex moved farther than this (metres) in the last quarter
            second. Displacement, not speed: contact keeps a few vertices trembling by
            fractions of a millimetre, which is rest for a camera.
        air_damping : float
            Damping rate, 1/s, while settling.
        min_seconds : float
            Always simulate at least this long.

        Returns
        -------
        float
            Simulated seconds taken.

        Raises
        ------
        SimulationError
            If the cloth still moves after ``max_seconds``.
        """
        window = int(np.ceil(0.25 / self.frame_dt))
        frames = 0
        moved = np.inf
        before = self.positions
        while frames * self.frame_dt < max_seconds:
            self.step(air_damping=air_damping)
            frames += 1
            if frames % window == 0:
                now = self.positions
                moved = float(np.linalg.norm(now - before, axis=1).max())
                before = now
                if moved < tolerance and frames * self.frame_dt >= min_seconds:
                    return frames * self.frame_dt
        raise SimulationError(f"cloth did not settle in {max_seconds:g} s (a vertex moved "
                              f"{1000 * moved:.1f} mm in the last 0.25 s)")

    def check_final(self) -> None:
        """Check every edge, the grippers' included, against the strain limit.

        Raises
        ------
        SimulationError
            If any edge is stretched beyond ``strain_limit`` (a spike at a gripper).
        """
        strain = self.max_strain()
        if strain > self.strain_limit:
            raise SimulationError(f"an edge at a gripper stretched by {100 * strain:.0f} % "
                                  f"(limit {100 * self.strain_limit:.0f} %) at the end")

    def _check(self) -> None:
        q = self._state.particle_q.numpy()
        if not np.isfinite(q).all():
            raise SimulationError("the cloth mesh exploded (non-finite positions)")
        extent = np.ptp(q, axis=0).max()
        if extent > 3.0 * np.ptp(self.rest, axis=0).max() + 0.5:
            raise SimulationError(f"the cloth mesh exploded (extent {extent:.2f} m)")
        strain = self.max_strain(away_from_grippers=True)
        if strain > self.strain_limit:
            raise SimulationError(f"an edge stretched by {100 * strain:.0f} % (limit "
                                  f"{100 * self.strain_limit:.0f} %) at t = {self.time:.2f} s")



def warm_up() -> float:
    """Load (or, the first time on a machine, compile) the engine's kernels.

    Steps a tiny cloth once, so that the kernels a process needs are ready; warp caches
    compiled kernels on disk (``~/.cache/warp``), so only the first run on a machine
    compiles.

    Returns
    -------
    float
        Seconds taken.
    """
    t0 = time.perf_counter()
    from garment_perception.sim.meshes import rectangle_mesh

    rest, tri, _ = rectangle_mesh(0.1, 0.1, nx=2, ny=2)
    sim = ClothSimulation(rest, tri, substeps=1, iterations=1)
    sim.grasp("warm-up", rest[0])
    sim.step()
    return time.perf_counter() - t0
