# capture.yaml — a free-floating servicer captures a tumbling target satellite (docs/planner.md).
#
# Units: SI throughout (m, kg, s, rad, rad/s).  Frames: W is inertial; at t = 0 the servicer's
# base frame coincides with W (x toward the target, z "up" out of the arm's mounting face).
# Every number below says where it comes from.  The trajlut scenario schema is this file:
# every field is validated on load (unknown fields are errors, so typos cannot go unnoticed).
name: capture

robot:
  # 7-DOF arm with LBR iiwa 14 R820-like kinematics, limits and masses (see the URDF's header).
  urdf: robots/servicer_iiwa.urdf
  gripper:
    link: gripper            # URDF link carrying the gripper frame
    xyz: [0, 0, 0.15]        # tool point between the fingers, 0.15 m beyond the flange (a typical
    rpy: [0, 0, 0]           # parallel gripper); z = approach direction

base:
  type: free_floating
  pose: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # X_WBase at t = 0
  # The arm's root link on the +z face of the bus, 0.30 m in from its +x edge (toward the target).
  mount: {xyz: [0.45, 0, 0.75], rpy: [0, 0, 0]}
  # ~500 kg class servicer (e.g. DLR's DEOS servicer was planned at ~ 550 kg).
  mass: 500
  com: [0, 0, 0]
  # Uniform solid 1.5 m cube: I = m a^2 / 6 = 500 * 2.25 / 6 = 187.5 kg m^2 about every axis.
  inertia: {ixx: 187.5, iyy: 187.5, izz: 187.5}
  shapes:
    - {name: bus, type: box, size: [1.5, 1.5, 1.5]}

target:
  name: satellite
  # 250 kg: a 220 kg bus plus two 15 kg solar panels.
  mass: 250
  # From the shapes below, taken as uniform solids about the target's COM (the bus centre):
  #   bus 220 kg, 1.2 x 1.0 x 1.0 m:  Ixx = 220/12 (1.0^2+1.0^2) = 36.67, Iyy = Izz = 220/12 (1.2^2+1.0^2) = 44.73
  #   each panel 15 kg, 0.6 x 2.0 x 0.03 m at y = +-1.55 m (own axes: 5.001, 0.451, 5.450)
  #   plus m d^2 = 15 * 1.55^2 = 36.04 on Ixx and Izz:  two panels add 82.08 / 0.90 / 82.98.
  # Totals (rounded): diag(118.75, 45.63, 127.71) kg m^2 — asymmetric, x the intermediate axis.
  inertia: {ixx: 118.75, iyy: 45.63, izz: 127.71}
  # Body frame B: origin at the COM, x toward the servicer's side is -x (the handle face).
  shapes:
    - {name: bus, type: box, size: [1.2, 1.0, 1.0]}
    - {name: panel_left, type: box, size: [0.6, 2.0, 0.03], xyz: [0, 1.55, 0]}
    - {name: panel_right, type: box, size: [0.6, 2.0, 0.03], xyz: [0, -1.55, 0]}
    # Grasp handle: a 0.20 m bar of 0.02 m radius along y, standing 0.10 m off the -x face.
    - {name: handle, type: capsule, radius: 0.02, length: 0.20, xyz: [-0.70, 0, 0], rpy: [-1.5707963267948966, 0, 0]}
  grasp:
    # At capture the gripper frame coincides with this frame: origin on the handle's axis, z
    # pointing into the target (+x of B: the approach direction), x along -z of B.
    xyz: [-0.70, 0, 0]
    rpy: [0, 1.5707963267948966, 0]
    feature: handle          # the shape the gripper closes on (see collision.exemptions)
  motion: {type: tumbling}   # torque-free rotation, COM at rest relative to the servicer
  initial_state:
    # COM 1.45 m ahead of and 0.50 m above the arm mount (1.53 m away): the handle then lies
    # 0.76 m from the iiwa's shoulder (joint 2), well inside its 1.10 m reach to the tool point,
    # so it stays reachable as the target turns (a damped-least-squares IK sweep over 200
    # random cells, T in {4, 5, 6.5} s, fixed base, no collision terms, reached the grasp pose in
    # 187 of them;
    # the misses are corners with +ry / +wy, which lift the handle out of the workspace).
    # With the planner (4 cold starts per cell) 12 of 13 sampled cells converged when this file
    # was written (4-9 s each on one core); the all-positive corner (cell 728) was infeasible.
    position: [1.90, 0, 1.25]
    rotation_vector: [0, 0, 0]
    velocity: [0, 0, 0]
    angular_velocity: [0, 0, 0]   # overridden per cell by the task-space axes below

# Table axes (6-D, attitude as a rotation vector and angular velocity).
# 3 points per axis: 3^6 = 729 cells.  Attitude +-0.1745 rad = +-10 deg about each axis;
# tumbling +-0.0698 rad/s = +-4 deg/s about each body axis.
task_space:
  - {param: rx, lo: -0.1745, hi: 0.1745, n: 3}
  - {param: ry, lo: -0.1745, hi: 0.1745, n: 3}
  - {param: rz, lo: -0.1745, hi: 0.1745, n: 3}
  - {param: wx, lo: -0.0698, hi: 0.0698, n: 3}
  - {param: wy, lo: -0.0698, hi: 0.0698, n: 3}
  - {param: wz, lo: -0.0698, hi: 0.0698, n: 3}

collision:
  # 2 cm: the capsules already enclose the links; the margin covers the spacing of the via
  # points (at 40 via points over <= 12 s and link speeds < 1 m/s, ~0.3 m between samples is the
  # worst case, so the planner re-checks a fine grid) and modelling error.
  safety_margin: 0.02
  pairs:
    # Group names: a URDF link, arm (every arm shape), base, target, target/<shape>.
    - {a: arm, b: target}
    # Links that can swing down to the bus (iiwa_link_0/1 sit on it).
    - {a: [iiwa_link_2, iiwa_link_3, iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper], b: base}
    # Self-collision: link pairs at least three joints apart (closer ones share a joint and overlap).
    - {a: [iiwa_link_0, iiwa_link_1], b: [iiwa_link_4, iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_2, b: [iiwa_link_5, iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_3, b: [iiwa_link_6, iiwa_link_7, gripper]}
    - {a: iiwa_link_4, b: [iiwa_link_7, gripper]}
  exemptions:
    # The gripper closes around the handle: not enforced in the last 20 % of [0, T].
    - {a: gripper, b: target/handle, after: 0.8}

problem:
  # Initial joint configuration [rad] (qdot(0) = 0): a ready pose, tool point 0.30 m short of and
  # 0.35 m above the nominal (non-rotated) handle, approach axis along +x; closest pair 0.13 m.
  q0: [0.0, -0.51, 0.0, -1.77, 0.0, 0.32, 0.0]
  via_points: 40           # tens to a hundred along [0, T]
  control_points: 6        # free B-spline control points per joint (q(0), qdot(0) fixed)
  # The handle moves at most 0.70 m * 0.121 rad/s (|w| for 4 deg/s on each axis) = 0.085 m/s;
  # 4 s is about the fastest the arm covers ~1 m within its velocity limits, 12 s bounds the
  # target's rotation to ~80 deg.
  T_min: 4
  T_max: 12
  tolerances:
    position: 0.005        # m: a handle bar of 0.02 m radius in a parallel gripper
    orientation: 0.035     # rad (2 deg)
    velocity: 0.005        # m/s: relative speed at contact
  weights:
    joint_acceleration: 1.0    # on the integral of |qddot|^2 [rad^2/s^3]
    base_attitude: 10.0        # on the base's rotation angle^2 at T [rad^2]: 0.1 rad costs 0.1

solver:
  max_evaluations: 300     # per start
  ftol_rel: 1.0e-6
  xtol_rel: 1.0e-6
  starts: 4                # initial guesses per cell (neighbour seeds first)
