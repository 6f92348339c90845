"""What flows between the stages of a frame (:mod:`hexavoid.sim.frame`): the NamedTuples
that :func:`~hexavoid.sim.loop.run_frames` takes and passes on, each read by field name in
compiled code (numba compiles a NamedTuple as a tuple: a field is read at its position, at no
cost). They are built by :mod:`hexavoid.sim.inputs`, once a run.

Units are in the names (``_m``, ``_s``, ``_mps``) or said in the comments; vectors are NED.
The packed parameter arrays inside them (``FlightParams``' ``V_*`` and ``C_*``,
``GuidanceInputs.opts``' ``G_*`` and ``R_*``, ``pack_lidar``'s ``L_*``, ``pack_tracker``)
stay flat float arrays indexed by named constants (``docs/architecture.md``: conventions).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hexavoid.estimation.tracker import TrackFilter, Tracks
from hexavoid.perception.clusters import ClusterWork

__all__ = ["FlightParams", "FrameWork", "SightedSpheres", "Perception", "TrackerInputs",
           "GuidanceInputs", "StopRule", "NominalFlight", "SightedFrames"]  # fmt: skip


class FlightParams(NamedTuple):
    """The ``vehicle`` argument: what the 100 Hz steps (:func:`~hexavoid.sim.inner_loop.fly`)
    fly with (:func:`~hexavoid.sim.inputs.flight_params`)."""

    vehicle: np.ndarray  # pack_vehicle: the rigid body's constants (V_*)
    controller: np.ndarray  # pack_controller: the gains and the speed limit (C_*)
    B: np.ndarray  # (4, 6) eq 6's allocation matrix: u = B @ w2
    B_pinv: np.ndarray  # (6, 4) its minimum-norm right inverse


class FrameWork(NamedTuple):
    """The ``work`` argument: a frame's scratch space, allocated once a world for as many
    points as all its obstacles' surfaces hold (:func:`~hexavoid.sim.inputs.frame_work`)."""

    points: np.ndarray  # (n, 3) [m, NED]: the LiDAR's returned points (sim.frame.sense)
    inside: np.ndarray  # (n,) bool: a surface point's in-the-pyramid flag (visible_points_into)
    farthest_pair: tuple  # perception.farthest_pair.farthest_pair_work
    clusters: ClusterWork  # perception.clusters.cluster_work
    union: np.ndarray  # (n, 3): room for the points of joined clusters (join_same_spheres)


class SightedSpheres(NamedTuple):
    """The spheres that a sighting's run measured (its :class:`Perception`'s outputs)."""

    spheres: np.ndarray  # (frames, C, 5): [cx, cy, cz, r, points] [m, NED] a cluster
    n_spheres: np.ndarray  # (frames,) int64


class Perception(NamedTuple):
    """The ``perception`` argument of the loop: the clustering's settings and, per frame, the
    measured spheres of its clusters (:func:`~hexavoid.sim.frame.observe`)."""

    tol_m: float  # [m] points this close join one cluster
    min_points: int  # a smaller component is noise
    same_sphere_m: float  # [m] clusters on one sphere this closely are one (0: never)
    spheres: np.ndarray  # output (frames, C, 5): [cx, cy, cz, r, points] [m, NED] a cluster
    n_spheres: np.ndarray  # output (frames,) int64: the clusters measured (at most C)
    sighted: SightedSpheres  # a sighting's run's, copied with its frames (none: 0 frames)


class TrackerInputs(NamedTuple):
    """The ``tracker`` argument of the loop: the multi-target tracker's state and settings
    (:mod:`hexavoid.estimation.tracker`), the tracks guidance may use this frame and the log."""

    tracks: Tracks  # K slots, each with track.py's arrays (the paper's filter)
    filt: TrackFilter  # every track's filter and life cycle, from the algorithm's estimator
    params: np.ndarray  # pack_tracker
    use: np.ndarray  # (K,) bool: the tracks guidance may use (sim.frame.usable)
    log: np.ndarray  # output (frames * K, TRACK_LOG_COLUMNS): a row a live track a frame
    n_log: np.ndarray  # output (1,) int64: the rows of ``log`` written


class GuidanceInputs(NamedTuple):
    """The ``guidance`` argument: the algorithm's settings and the memory it keeps between
    frames (:func:`~hexavoid.sim.inputs.guidance_state`)."""

    algorithm: int  # the registry's A_* code (A_KERNEL: an entry point's kernel decides)
    opts: np.ndarray  # pack_guidance (G_*), robust's pack_robust (R_*) appended at G_ROBUST
    goal_ned_m: np.ndarray  # (3,) [m, NED]
    safety_margin_m: float  # [m] d_sm: r_s = a track's running max radius + d_sm
    hold_s: float  # [s] avoid_hold_s
    memory: np.ndarray  # (8,) [psi_cmd, hold_until_s, aim (3), robust's three]; overwritten


class StopRule(NamedTuple):
    """The ``stop`` argument: the stop rule ``goal_and_clear``
    (:func:`~hexavoid.sim.frame.ends_at_goal`)."""

    at_goal: bool  # the rule is on (else the run flies to its duration)
    tolerance_m: float  # [m] within this of the goal
    speed_mps: float  # [m/s] and slower than this


class NominalFlight(NamedTuple):
    """The ``nominal`` argument: a flight with no obstacle
    (:func:`~hexavoid.sim.loop.nominal_flight`), whose frames
    :func:`~hexavoid.sim.frame.advance` copies while a run follows it."""

    states: np.ndarray  # (steps, 12)
    wrenches: np.ndarray  # (steps, 4)
    velocities_ned: np.ndarray  # (steps, 3) [m/s]
    frames: np.ndarray  # (frames, FRAME_COLUMNS)
    n_frames: int  # the frames it flew (0: none)


class SightedFrames(NamedTuple):
    """The ``sighted`` argument: what a sighting's run (:class:`~hexavoid.sim.inputs.Sighting`)
    recorded of the frames it sensed, which :func:`~hexavoid.sim.frame.observe` copies in a
    frame started in the same state (its spheres travel in :attr:`Perception.sighted`)."""

    states: np.ndarray  # (steps, 12): a frame's state at its first step
    frames: np.ndarray  # (frames, FRAME_COLUMNS): FRAME_N_VISIBLE, the points it saw
    visible: np.ndarray  # (frames, obstacles): each obstacle's points returned
    n_frames: int  # the frames it sensed (0: none)
