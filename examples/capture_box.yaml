# capture_box.yaml — a 6-DOF arm on a free-floating servicer captures a tumbling box (docs/planner.md).
#
# The second free-floating example, with a different arm (6 joints, no redundancy) and a target of
# one convex body: it exercises the planner's truth checks on a robot other than the iiwa.
# Units: SI throughout (m, kg, s, rad, rad/s).  Frames: W is inertial; at t = 0 the servicer's base
# frame coincides with W (x toward the target, z out of the arm's mounting face).
name: capture_box

robot:
  # 6-DOF yaw-pitch-pitch-roll-pitch-roll arm, ~1.1 m reach (see the URDF's header).
  urdf: robots/servicer_arm6.urdf
  gripper:
    link: gripper            # URDF link carrying the gripper frame
    xyz: [0, 0, 0.15]        # tool point 0.15 m beyond the flange; z = approach direction
    rpy: [0, 0, 0]

base:
  type: free_floating
  pose: {xyz: [0, 0, 0], rpy: [0, 0, 0]}   # X_WBase at t = 0
  # The arm's root link on the +z face of the bus, 0.25 m in from its +x edge (toward the target).
  mount: {xyz: [0.35, 0, 0.6], rpy: [0, 0, 0]}
  # ~300 kg class small servicer, a uniform solid 1.2 m cube: I = m a^2 / 6 = 300 * 1.44 / 6 = 72.
  mass: 300
  com: [0, 0, 0]
  inertia: {ixx: 72, iyy: 72, izz: 72}
  shapes:
    - {name: bus, type: box, size: [1.2, 1.2, 1.2]}

target:
  name: box
  # A 200 kg box 0.9 x 0.7 x 0.5 m, uniform: Ixx = 200/12 (0.7^2+0.5^2) = 12.33,
  # Iyy = 200/12 (0.9^2+0.5^2) = 17.67, Izz = 200/12 (0.9^2+0.7^2) = 21.67 kg m^2 (three distinct
  # moments: a genuinely tumbling motion, y the intermediate axis).
  mass: 200
  inertia: {ixx: 12.33, iyy: 17.67, izz: 21.67}
  shapes:
    - {name: body, type: box, size: [0.9, 0.7, 0.5]}
    # Grasp handle: a 0.20 m bar of 0.02 m radius along y, standing 0.10 m off the -x face.
    - {name: handle, type: capsule, radius: 0.02, length: 0.20, xyz: [-0.55, 0, 0], rpy: [-1.5707963267948966, 0, 0]}
  grasp:
    # At capture the gripper frame coincides with this frame: origin on the handle's axis, z
    # pointing into the box (+x of B), x along -z of B.
    xyz: [-0.55, 0, 0]
    rpy: [0, 1.5707963267948966, 0]
    feature: handle
  motion: {type: tumbling}   # torque-free rotation, COM at rest relative to the servicer
  initial_state:
    # COM 1.60 m ahead of and 0.50 m above the arm mount: the handle (x = 1.40 m) lies 0.15 m beyond
    # the tool point of the ready pose below, at its height.
    position: [1.95, 0, 1.10]
    rotation_vector: [0, 0, 0]
    velocity: [0, 0, 0]
    angular_velocity: [0, 0, 0]   # overridden per cell by the task-space axes below

# Table axes: tumbling rate about the box's y and z axes, 3 points each (9 cells).
# +-0.0698 rad/s = +-4 deg/s.
task_space:
  - {param: wy, lo: -0.0698, hi: 0.0698, n: 3}
  - {param: wz, lo: -0.0698, hi: 0.0698, n: 3}

collision:
  # 2 cm, as capture.yaml: the capsules enclose the links; the planner re-checks a grid 10x finer
  # than the via points and refines a cell whose margin fails between them.
  safety_margin: 0.02
  pairs:
    - {a: arm, b: target}
    - {a: [arm_link_2, arm_link_3, arm_link_4, arm_link_5, gripper], b: base}
    # Self-collision: links at least three joints apart.
    - {a: [arm_link_0, arm_link_1], b: [arm_link_3, arm_link_4, arm_link_5, gripper]}
    - {a: arm_link_2, b: [arm_link_5, gripper]}
  exemptions:
    # The gripper closes around the handle: not enforced in the last 20 % of [0, T].
    - {a: gripper, b: target/handle, after: 0.8}

problem:
  # Ready pose [rad] (qdot(0) = 0): shoulder 0.6 and elbow 1.2 forward, wrist -0.23 so the approach
  # axis points along +x; the tool point at (1.25, 0, 1.11) m, 0.15 m short of the handle.
  q0: [0.0, 0.6, 1.2, 0.0, -0.23, 0.0]
  via_points: 30
  control_points: 6
  T_min: 3
  T_max: 10
  tolerances:
    position: 0.005        # m
    orientation: 0.035     # rad (2 deg)
    velocity: 0.005        # m/s
  weights:
    joint_acceleration: 1.0
    base_attitude: 10.0

solver:
  max_evaluations: 300     # per start
  ftol_rel: 1.0e-6
  xtol_rel: 1.0e-6
  starts: 2                # initial guesses per cell
