"""A scenario packed into the arguments of :func:`hexavoid.sim.loop.run_frames`.

The compiled loop takes flat arrays and the NamedTuples of :mod:`hexavoid.sim.stages`; this
module is where a validated :class:`~hexavoid.sim.scenario.Scenario` becomes them, once a run.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hexavoid.estimation.tracker import TrackerParams, new_tracks, pack_tracker, tracker_filter
from hexavoid.guidance.command import algorithm_code, new_memory
from hexavoid.guidance.kernel import KERNEL_MEMORY, NO_KERNEL, checked_kernel
from hexavoid.guidance.options import GuidanceParams, pack_guidance
from hexavoid.guidance.registry import entry
from hexavoid.guidance.robust_params import pack_robust, robust_estimator
from hexavoid.params import EstimatorParams
from hexavoid.perception.bounding import ENCLOSE_ALL, ENCLOSE_FARTHEST_PAIR, farthest_pair_work
from hexavoid.perception.clusters import cluster_work
from hexavoid.perception.params import PerceptionParams
from hexavoid.perception.sphere_fit import ENCLOSE_SPHERE_FIT
from hexavoid.sensing.lidar import pack_lidar, xyz_rows
from hexavoid.sim.frame import TRACK_LOG_COLUMNS
from hexavoid.sim.scenario import Scenario
from hexavoid.sim.stages import (
    FlightParams,
    FrameWork,
    GuidanceInputs,
    NominalFlight,
    Perception,
    SightedFrames,
    SightedSpheres,
    StopRule,
    TrackerInputs,
)
from hexavoid.sim.trace import FRAME_COLUMNS
from hexavoid.vehicle.control import pack_controller
from hexavoid.vehicle.dynamics import N_STATE, pack_vehicle
from hexavoid.vehicle.mixer import allocation_matrix, allocation_pinv
from hexavoid.world.obstacles import Obstacle, sphere_surface_points

__all__ = [
    "World",
    "build_world",
    "frame_work",
    "perception_state",
    "tracker_state",
    "guidance_state",
    "kernel_state",
    "LoopInputs",
    "Nominal",
    "nominal_of",
    "Sighting",
    "sighting_of",
    "loop_inputs",
    "flight_params",
    "enclose_code",
    "sighting_key",
]


class World(NamedTuple):
    """A scenario's obstacles as the loop reads them, built once and read only, so that the
    runs of one encounter can share them; with the frame's scratch space sized for them."""

    obstacles: list[Obstacle]
    surfaces: tuple  # each obstacle's surface points about its centre, as rows x, y, z (3, n)
    centres: np.ndarray  # (obstacles, frames, 3) [m, NED] at the frame times
    velocities: np.ndarray  # (obstacles, frames, 3) [m/s, NED]
    radii: np.ndarray  # (obstacles,) [m]
    work: FrameWork  # frame_work(surfaces)


def build_world(sc: Scenario) -> World:
    """The obstacles of ``sc``, each with its surface point cloud, and their motion at the
    frame times."""
    obstacles = [
        Obstacle(
            radius_m=o.radius_m,
            r0_ned=np.array(o.position_ned_m),
            v0_ned=np.array(o.velocity_ned_mps),
            a_ned=np.array(o.acceleration_ned_mps2),
            surface_body=sphere_surface_points(o.radius_m, o.point_spacing_m),
        )
        for o in sc.obstacles
    ]
    n_frames = sc.n_steps // sc.steps_per_frame
    t_frames_s = (np.arange(n_frames) * sc.steps_per_frame * sc.controller.dt_s)[:, None]
    centres = np.array([ob.position(t_frames_s) for ob in obstacles]).reshape(-1, n_frames, 3)
    velocities = np.array([ob.velocity(t_frames_s) for ob in obstacles]).reshape(-1, n_frames, 3)
    surfaces = tuple(xyz_rows(ob.surface_body) for ob in obstacles) or (np.empty((3, 0)),)
    radii = np.array([ob.radius_m for ob in obstacles])
    return World(obstacles, surfaces, centres, velocities, radii, frame_work(surfaces))


def frame_work(surfaces: tuple) -> FrameWork:
    """The scratch space of a frame, allocated once a world: for the LiDAR test
    (:func:`~hexavoid.sim.frame.sense`) room for every point of the ``surfaces`` (each (3, n))
    and a flag for each, the farthest-pair search's arrays for as many points, the
    clustering's (:func:`~hexavoid.perception.clusters.cluster_work`) and room for as many
    points again (:func:`~hexavoid.perception.same_sphere.join_same_spheres`)."""
    n = max(1, sum(s.shape[1] for s in surfaces))
    return FrameWork(np.empty((n, 3)), np.empty(n, dtype=np.bool_), farthest_pair_work(n),
                     cluster_work(n), np.empty((n, 3)))  # fmt: skip


_NO_SPHERES = SightedSpheres(np.empty((0, 1, 5)), np.empty(0, np.int64))


def perception_state(pp: PerceptionParams, n_frames: int,
                     sighted: SightedSpheres = _NO_SPHERES) -> Perception:  # fmt: skip
    """The ``perception`` argument for ``n_frames`` frames (``sighted``: a
    :class:`Sighting`'s ``spheres``)."""
    return Perception(float(pp.cluster_tol_m), int(pp.min_points), float(pp.same_sphere_m),
                      np.full((n_frames, pp.max_clusters, 5), np.nan),
                      np.zeros(n_frames, np.int64), sighted)  # fmt: skip


def tracker_state(ep: EstimatorParams, tp: TrackerParams, max_clusters: int, period_s: float,
                  exact_transition: bool, n_frames: int) -> TrackerInputs:  # fmt: skip
    """The ``tracker`` argument: ``tp.capacity`` empty slots (each at ``ep``'s prior) for up
    to ``max_clusters`` clusters a frame, for ``n_frames`` frames."""
    filt = tracker_filter(ep, period_s, exact_transition)
    return TrackerInputs(new_tracks(tp.capacity, max_clusters, filt), filt, pack_tracker(tp),
                         np.zeros(tp.capacity, np.bool_),
                         np.empty((n_frames * tp.capacity, TRACK_LOG_COLUMNS)),
                         np.zeros(1, np.int64))  # fmt: skip


def guidance_state(
    gp: GuidanceParams, goal_ned: np.ndarray, psi0_rad: float, robust: np.ndarray | None = None
) -> GuidanceInputs:
    """The ``guidance`` argument of the frame step; ``robust`` (:func:`pack_robust`) is
    appended to the options (``G_ROBUST`` on), which ``robust`` reads."""
    opts = pack_guidance(gp)
    if robust is not None:
        opts = np.concatenate((opts, robust))
    return GuidanceInputs(algorithm_code(gp.algorithm), opts, goal_ned, gp.safety_margin_m,
                          gp.avoid_hold_s, new_memory(psi0_rad))  # fmt: skip


def kernel_state(gp: GuidanceParams) -> tuple:
    """The ``kernel`` argument of the loop: ``(decide, memory)``, the entry point's compiled
    decision (checked: :func:`~hexavoid.guidance.kernel.checked_kernel`) or, for a built-in,
    ``NO_KERNEL`` (:func:`~hexavoid.guidance.kernel.no_kernel`, never called); ``memory``
    zeros (``KERNEL_MEMORY``)."""
    kernel = entry(gp.algorithm).kernel
    decide = NO_KERNEL if kernel is None else checked_kernel(kernel, gp.algorithm)
    return decide, np.zeros(KERNEL_MEMORY)


def enclose_code(gp: GuidanceParams) -> int:
    """The measurement model of :func:`~hexavoid.sim.frame.perceive`: ``robust`` fits a
    sphere (its ``measurement``), the others bound the points as ``[guidance] bounding``
    says."""
    if entry(gp.algorithm).models == "robust" and gp.robust.measurement == "sphere_fit":
        return ENCLOSE_SPHERE_FIT
    return ENCLOSE_ALL if gp.bounding == "enclose_all" else ENCLOSE_FARTHEST_PAIR


class LoopInputs(NamedTuple):
    """The arguments of :func:`~hexavoid.sim.loop.run_frames`, in order
    (``run_frames(*inputs)``)."""

    x: np.ndarray  # the UAV's state at t = 0, overwritten by the run
    spf: int
    dt: float
    vehicle: FlightParams
    lid: np.ndarray
    surfaces: tuple
    centres: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    enclose: int
    perception: Perception
    tracker: TrackerInputs
    guidance: GuidanceInputs
    kernel: tuple  # (decide, memory): guidance.kernel
    stop: StopRule
    nominal: NominalFlight
    sighted: SightedFrames
    states: np.ndarray
    wrenches: np.ndarray
    velocities_ned: np.ndarray
    frames: np.ndarray
    visible: np.ndarray  # output (frames, obstacles): each obstacle's points seen; NaN until then
    work: FrameWork


class Nominal(NamedTuple):
    """A flight with no obstacle (:func:`~hexavoid.sim.loop.nominal_flight`) and what its
    100 Hz part depended on."""

    flight: NominalFlight  # the ``nominal`` argument of run_frames
    depends_on: tuple  # the packed vehicle and controller, the step and the steps per frame


def _flight_dependencies(vehicle: FlightParams, dt: float, spf: int) -> tuple:
    return tuple(a.tobytes() for a in vehicle) + (dt, spf)


def nominal_of(inputs: LoopInputs, n_frames: int) -> Nominal:
    """The first ``n_frames`` frames that ``run_frames`` flew into ``inputs``, as a nominal
    flight."""
    return Nominal(NominalFlight(inputs.states, inputs.wrenches, inputs.velocities_ned,
                                 inputs.frames, n_frames),
                   _flight_dependencies(inputs.vehicle, inputs.dt, inputs.spf))  # fmt: skip


class Sighting(NamedTuple):
    """What the LiDAR of a run saw, frame by frame, and the world it saw: a run of another
    algorithm on the same encounter sees the same in every frame it starts in the same state
    (:func:`~hexavoid.sim.loop.simulate_sighted`)."""

    flight: tuple  # (states, frames, n_frames) of the run
    world: World
    depends_on: tuple  # the obstacles, the LiDAR, the bounding and the frame times
    visible: np.ndarray  # (frames, obstacles): each obstacle's points returned in each frame
    spheres: SightedSpheres = _NO_SPHERES  # its clusters' spheres (Perception's outputs)

    def sighted(self) -> SightedFrames:
        """The ``sighted`` argument of run_frames."""
        states, frames, n_frames = self.flight
        return SightedFrames(states, frames, self.visible, n_frames)


def _sighting_dependencies(sc: Scenario) -> tuple:
    return (sc.obstacles, sc.lidar, enclose_code(sc.guidance), sc.perception,
            sc.controller.dt_s, sc.steps_per_frame, sc.n_steps)  # fmt: skip


def sighting_key(sc: Scenario) -> tuple:
    """What a run's sighting depends on: a run of ``sc`` may use a sighting (of the same
    encounter) only when its ``depends_on`` equals this (else :func:`loop_inputs` refuses it)."""
    return _sighting_dependencies(sc)


def sighting_of(sc: Scenario, world: World, inputs: LoopInputs, k_end: int) -> Sighting:
    """The frames that ``run_frames`` flew into ``inputs`` (``k_end`` steps), as a sighting."""
    n_frames = -(-k_end // inputs.spf)  # the frame a run stopped in was sensed too
    p = inputs.perception
    return Sighting((inputs.states, inputs.frames, n_frames), world, _sighting_dependencies(sc),
                    inputs.visible, SightedSpheres(p.spheres, p.n_spheres))  # fmt: skip


_NO_NOMINAL = NominalFlight(np.empty((0, N_STATE)), np.empty((0, 4)), np.empty((0, 3)),
                            np.empty((0, FRAME_COLUMNS)), 0)  # fmt: skip
_NO_SIGHTING = SightedFrames(np.empty((0, N_STATE)), np.empty((0, FRAME_COLUMNS)),
                             np.empty((0, 0)), 0)  # fmt: skip


def flight_params(sc: Scenario) -> FlightParams:
    """The vehicle, its controller (the speed limit included) and the allocation matrix and
    its inverse, as the 100 Hz loop takes them."""
    return FlightParams(pack_vehicle(sc.vehicle),
                        pack_controller(sc.controller, sc.guidance.speed_limit_mps),
                        allocation_matrix(sc.vehicle), allocation_pinv(sc.vehicle))  # fmt: skip


def loop_inputs(
    sc: Scenario, world: World, nominal: Nominal | None = None, sighting: Sighting | None = None
) -> LoopInputs:
    """The arguments of ``run_frames`` for ``sc`` in ``world``: the UAV at rest at its start,
    the packed parameters, ``nominal``'s flight (ValueError when another vehicle or controller
    flew it), ``sighting``'s frames (ValueError when it saw other obstacles, with another
    LiDAR or measured by another model: :func:`enclose_code`), and the output arrays: the
    frames filled with NaN, the states, wrenches and NED velocities left for ``run_frames``
    to write each step it records, and ``visible`` (frames, obstacles) filled with NaN."""
    gp = sc.guidance
    dt, spf, n_total = sc.controller.dt_s, sc.steps_per_frame, sc.n_steps
    n_frames = n_total // spf
    x = np.zeros(N_STATE)
    x[0:3] = sc.uav.position_ned_m
    x[8] = math.radians(sc.uav.yaw_deg)
    if sighting is not None and sighting.depends_on != _sighting_dependencies(sc):
        raise ValueError("the sighting was made of other obstacles, or by another LiDAR")
    vehicle = flight_params(sc)
    robust = entry(gp.algorithm).models == "robust"
    if nominal is not None and nominal.depends_on != _flight_dependencies(vehicle, dt, spf):
        raise ValueError("the nominal flight was flown by another vehicle or controller")
    return LoopInputs(
        x, spf, dt, vehicle, pack_lidar(sc.lidar), world.surfaces,
        world.centres, world.velocities, world.radii,
        enclose_code(gp),
        perception_state(sc.perception, n_frames,
                         _NO_SPHERES if sighting is None else sighting.spheres),
        tracker_state(robust_estimator(gp.robust) if robust else sc.estimator, sc.tracker,
                      sc.perception.max_clusters, sc.lidar.period_s, gp.exact_transition,
                      n_frames),
        guidance_state(gp, np.array(sc.uav.goal_ned_m), x[8],
                       pack_robust(gp.robust, sc.controller, sc.vehicle, sc.lidar,
                                   gp.speed_limit_mps) if robust else None),
        kernel_state(gp),
        StopRule(gp.stop_rule == "goal_and_clear", gp.goal_tolerance_m, gp.goal_speed_mps),
        _NO_NOMINAL if nominal is None else nominal.flight,
        _NO_SIGHTING if sighting is None else sighting.sighted(),
        np.empty((n_total, N_STATE)), np.empty((n_total, 4)), np.empty((n_total, 3)),
        np.full((n_frames, FRAME_COLUMNS), np.nan),
        np.full((n_frames, world.radii.shape[0]), np.nan), world.work,
    )  # fmt: skip
