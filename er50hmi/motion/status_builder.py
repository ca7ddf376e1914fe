"""Building the status snapshot from the worker's state.

Owns what the operator is told in each snapshot beyond the raw state: the
actual TCP pose in the base and in the selected frame, the warnings near a
singularity or a range limit, and the cycle figures (histogram percentiles,
refreshed a few times a second since they cost tens of microseconds).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from er50hmi.fieldbus.bus import DIGITAL_CHANNELS
from er50hmi.fieldbus.cia402 import error_text
from er50hmi.kinematics.orientation import matrix_to_pose
from er50hmi.kinematics.robot import SingularityDistances
from er50hmi.motion.jogs import singular_refusal
from er50hmi.motion.status import CycleInfo, PauseReason, Status

if TYPE_CHECKING:
    from er50hmi.motion.worker import MotionWorker

Joints = tuple[float, ...]

# Warn when a joint is this close to a range limit.
NEAR_LIMIT_DEG = 2.0
# Refresh the cycle figures every this many cycles (0.4 s at 2 ms).
CYCLE_INFO_EVERY = 200


def warnings_at(w: MotionWorker, q: Joints, sd: SingularityDistances) -> tuple[str, ...]:
    robot = w.robot
    out = []
    thr = robot.model.singularity
    if sd.wrist_deg < thr.wrist_warn_deg:
        out.append(f"near the wrist singularity (J5 = {q[4]:.2f} deg)")
    if sd.elbow_deg < thr.elbow_warn_deg:
        out.append("near the elbow singularity (arm stretched)")
    if sd.shoulder_mm < thr.shoulder_warn_mm:
        out.append(f"near the shoulder singularity ({sd.shoulder_mm:.0f} mm from the J1 axis)")
    lo, hi = robot.model.min_deg, robot.model.max_deg
    for i in range(robot.dof):
        if min(q[i] - lo[i], hi[i] - q[i]) < NEAR_LIMIT_DEG:
            out.append(f"J{i + 1} within {NEAR_LIMIT_DEG:g} deg of its range limit")
    m = w.motion
    if m is not None and m.warning:
        out.append(m.warning)
    return tuple(out)


def cycle_info(w: MotionWorker) -> CycleInfo:
    last = w.latest.cycle
    if w.cfg.sim_time:
        # On simulated time there is no lateness to report.
        return replace(last, cycles=w.cycles, sim_time=True, period_us=w.dt * 1e6)
    if w.cycles % CYCLE_INFO_EVERY != 0 and last.cycles:
        return last
    snap = w.stats.summary()
    return CycleInfo(
        period_us=float(snap["period_us"] or 0.0),
        lateness_p50_us=float(snap["lateness_p50_us"] or 0.0),
        lateness_p99_us=float(snap["lateness_p99_us"] or 0.0),
        lateness_max_us=float(snap["lateness_max_us"] or 0.0),
        exec_p99_us=float(snap["exec_p99_us"] or 0.0),
        overruns=int(snap["overruns"] or 0), skipped=int(snap["skipped"] or 0),
        cycles=int(snap["cycles"] or 0),
        realtime=w.cfg.realtime[0], realtime_message=w.cfg.realtime[1],
        sim_time=False)


def build_status(w: MotionWorker) -> Status:
    robot = w.robot
    frames = w.frames
    drives = w.drives
    act_pose = matrix_to_pose(robot.forward_rows(drives.act_q, frames.tool), robot.convention)
    cmd_pose = matrix_to_pose(robot.forward_rows(w.cmd_q, frames.tool), robot.convention)
    codes = drives.inp.error_code
    sd = robot.singularity(w.cmd_q)
    m = w.motion
    active = m.kind if m is not None else ("EStop" if w.brake is not None else "")
    return Status(
        seq=w.seq, t_s=w.t, joints_deg=drives.act_q, cmd_joints_deg=w.cmd_q,
        tcp_pose=tuple(act_pose), tcp_pose_frame=frames.pose_in_frame(act_pose),
        cmd_tcp_pose=tuple(cmd_pose),
        tcp_speed_mm_s=w.safety.commanded_speed(w.cmd_q, w.cmd_v, frames.tool),
        cmd_joint_vel_deg_s=tuple(w.cmd_v), act_joint_vel_deg_s=drives.act_v,
        following_error_deg=tuple(a - b for a, b in zip(w.cmd_q, drives.act_q, strict=True)),
        axis_states=tuple(w.axes), group_state=w.group,
        drive_states=tuple(s.value if s is not None else "unknown" for s in drives.states),
        drive_errors=tuple(codes), powered=drives.powered,
        drive_error_texts=tuple(error_text(code) if code else "" for code in codes),
        estop_latched=w.estop_latched, stop_held=w.stop_held, paused=w.paused,
        pause_reason=w.pause_reason if w.paused else PauseReason.NONE,
        mode=w.mode, speed_mode=w.speed_mode, override_percent=w.override * 100,
        frame=frames.frame_name, tool=frames.tool_name,
        frames=frames.frame_names, tools=tuple(frames.tools), frame_poses=frames.poses(),
        lease_alive=w._lease_alive(), active_command=active,
        active_id=m.id if m is not None else 0, active_tag=m.tag if m is not None else 0,
        progress=m.progress if m is not None else 0.0,
        queued=len(w.plans), last_id=w.last_id,
        warnings=warnings_at(w, w.cmd_q, sd), error=w.error or w.crashed,
        cartesian_jog_refusal=singular_refusal(robot, w.cmd_q, sd),
        braking=w.brake is not None or w.disable_at is not None,
        joint_min_deg=robot.model.min_deg, joint_max_deg=robot.model.max_deg,
        error_kind=w.error_kind, compensation=drives.compensation,
        recording=w.recorder.path, cycle=cycle_info(w),
        digital_in=drives.inp.digital_in, digital_out=drives.out.digital_out,
        digital_channels=DIGITAL_CHANNELS, missed_frames=drives.inp.missed_frames,
        estop_chain=w.estop_chain, enabling_device=w.enabling,
        mode_key=w.mode_key.value if w.mode_key is not None else "",
    )
