# gaitzmp body model: human13 with toes, a planar 15-DOF linkage: each foot split at the metatarsal heads into a
# rear foot and a toe segment joined by a metatarsophalangeal (MTP) hinge.  Everything else is human13's.
#
# Every length and position below is a fraction of body height H, every mass a
# fraction of body mass m; the code scales them to the scenario's m and H and
# reads nothing about the body from anywhere else.
#
# Frame: x forward, y up (ground normal).  Each segment has a *neutral frame*:
# the frame it has when every angle is zero (standing upright, arms hanging,
# feet flat).  Point coordinates are given in that frame, relative to the
# segment's origin (the joint that attaches it to its parent).  A segment's
# absolute angle is its parent's absolute angle plus its own joint angle
# (positive counter-clockwise: a hanging segment swings its distal end forward).
#
# Sources
#   mass fractions: the paper's Table 1 (Winter 1979).
#   lengths and centre-of-mass fractions: Winter, D. A., Biomechanics and Motor
#     Control of Human Movement, 4th ed. (2009), Table 4.1 / Figure 4.1.
#   foot: ankle height 0.039 H above the sole, foot length 0.152 H (Winter);
#     heel 0.2 x foot length behind the ankle, toe tip 0.8 x foot length ahead
#     (human13's; docs/models.md#body).
#   toes: the MTP hinge under the metatarsal heads, on the sole (the ball point,
#     l_ball/r_ball), 0.71 x foot length from the heel: OpenSim gait2392's mtp
#     joint (0.1788 m along its calcaneus) with its heel and toe-tip markers
#     (-0.02 m, 0.26 m); the toe tip then 0.29 x foot length ahead of it, as in
#     gait2392.  Toe mass 15 % of the foot's: gait2392 and Rajagopal et al.
#     2016 (toes 0.2166 kg of a 1.467 kg foot, 14.8 %); the whole foot's mass
#     and centre of mass stay human13's.  On the sole, not 1-2 cm above it
#     where the metatarsal heads' centres are: with point contacts the heel
#     rises about the ball point itself (our modelling choice).
#   MTP range: plantarflexion 20 deg (D'Hondt, De Groote & Afschrift 2024,
#     PLoS Comput Biol 20:e1012219, their model's range -20..50 deg);
#     dorsiflexion 60 deg (1.05 rad, the bound of PredSim, Falisse et al. 2022,
#     J R Soc Interface 19:20220068), above the 35-42 deg people reach in
#     walking and the 38-49 deg those two models predict.
#   MTP torque: actuated, strength 0.4 N m/kg, the order of the toe flexors'
#     maximal moment about the MTP (Goldmann & Brueggemann 2012, J Anat
#     221:187).  Not the passive spring-damper of PredSim (Falisse et al. 2022,
#     J R Soc Interface 19:20220068: k = 25 N m/rad, c = 2 N m s/rad, no
#     actuator), measured: the walk with it ends infeasible, the MTP torque
#     about 110 N m off the spring's in the heel-off stages, where the forefoot
#     carries the body and the toes must hold their share of it
#     (docs/decisions.md#toes).  A passive joint stays possible in a model
#     (``passive: {stiffness, damping}``).
#   strength (N m per kg of body mass, scaled with the body's mass): the maximal
#     voluntary torque of the joint's stronger direction, rounded: about 3 at
#     hip, knee and ankle, about 1 at shoulder and elbow (adults; less for women
#     and older adults).  Anderson, Madigan & Nussbaum 2007, J Biomech 40:3105
#     (torque vs angle and velocity); Harbo, Brincks & Andersen 2012, Eur J Appl
#     Physiol 112:267 (isometric norms by age and sex).  One value per joint,
#     both directions: the effort cost divides each torque by it.
#   joint ranges: normal active range of motion, American Academy of
#     Orthopaedic Surgeons (Greene & Heckman, The Clinical Measurement of Joint
#     Motion, 1994), converted to this model's sign conventions.

name: human15
defaults:
  mass: 80.0       # kg
  height: 1.75     # m

# Generalized coordinates, in the order of q (docs/method.md#linkage).  limits: [lower, upper] in rad (m for
# the pelvis translations); null = unbounded on that side.  strength: the
# joint's maximal torque in N m/kg (actuated joints; see Sources).
coordinates:
  - {name: pelvis_x,   kind: slide_x, limits: [null, null]}
  - {name: pelvis_y,   kind: slide_y, limits: [0.0, null]}
  # hip: flexion +120 deg (2.09), extension -30 deg (-0.52)
  - {name: r_hip,      kind: hinge,   limits: [-0.52, 2.09], strength: 3.0}
  # knee: flexion is negative here (shank swings back); 135 deg flexion
  - {name: r_knee,     kind: hinge,   limits: [-2.36, 0.0], strength: 3.0}
  # ankle: plantarflexion -50 deg (-0.87); dorsiflexion +40 deg (0.70).  AAOS's
  # 20 deg is active and non-weight-bearing; standing on the foot (the case of
  # every stance ankle here) the tibia inclines further over the flat foot: the
  # weight-bearing lunge test measures it (Bennell et al. 1998, Aust J
  # Physiother 44:175, the test's reliability; Rabin et al. 2015, J Athl Train
  # 50:30, 64 young men: weight-bearing dorsiflexion well above the
  # non-weight-bearing one), with norms of about 35-45 deg for healthy adults;
  # 40 deg is the middle of that band.
  - {name: r_ankle,    kind: hinge,   limits: [-0.87, 0.70], strength: 3.0}
  - {name: l_hip,      kind: hinge,   limits: [-0.52, 2.09], strength: 3.0}
  - {name: l_knee,     kind: hinge,   limits: [-2.36, 0.0], strength: 3.0}
  - {name: l_ankle,    kind: hinge,   limits: [-0.87, 0.70], strength: 3.0}
  # trunk, absolute from the vertical: forward bend (negative) to 90 deg for
  # reaching the ground, backward extension (positive) 30 deg (lumbar 25-30 deg)
  - {name: trunk,      kind: hinge,   limits: [-1.57, 0.52]}
  # shoulder: flexion +180 deg (3.14), extension -60 deg (-1.05)
  - {name: r_shoulder, kind: hinge,   limits: [-1.05, 3.14], strength: 1.0}
  # elbow: flexion +150 deg (2.62), no hyperextension
  - {name: r_elbow,    kind: hinge,   limits: [0.0, 2.62], strength: 1.0}
  - {name: l_shoulder, kind: hinge,   limits: [-1.05, 3.14], strength: 1.0}
  - {name: l_elbow,    kind: hinge,   limits: [0.0, 2.62], strength: 1.0}
  # MTP: positive = toes dorsiflexed (raised relative to the foot); passive (see Sources)
  - {name: r_mtp,      kind: hinge,   limits: [-0.35, 1.05], strength: 0.4}
  - {name: l_mtp,      kind: hinge,   limits: [-0.35, 1.05], strength: 0.4}

# The floating base is the trunk; its origin is the hip joint centre (`hip`),
# placed at (pelvis_x, pelvis_y) and rotated by `trunk`.  Children follow.
#
# Per segment: parent (null for the base), joint (the coordinate rotating it),
# origin (named point where it attaches; for the base: hip), mass_fraction,
# points (named points in the neutral frame, x H), and com (x H) or
# com_fraction (fraction of the way from the origin to the point named in
# `distal`).
segments:
  - name: trunk              # trunk + head + neck; hip -> shoulder 0.288 H up
    parent: null
    joint: trunk
    origin: hip
    mass_fraction: 0.578
    points: {shoulder: [0.0, 0.288]}
    distal: shoulder
    com_fraction: 0.626

  - name: r_thigh            # hip -> knee 0.245 H
    parent: trunk
    joint: r_hip
    origin: hip
    mass_fraction: 0.100
    points: {r_knee: [0.0, -0.245]}
    distal: r_knee
    com_fraction: 0.433
  - name: r_shank            # knee -> ankle 0.246 H
    parent: r_thigh
    joint: r_knee
    origin: r_knee
    mass_fraction: 0.0465
    points: {r_ankle: [0.0, -0.246]}
    distal: r_ankle
    com_fraction: 0.433
  - name: r_foot             # rear foot: heel 0.2 x 0.152 H behind the ankle, ball 0.71 x 0.152 H from the heel
    parent: r_shank
    joint: r_ankle
    origin: r_ankle
    mass_fraction: 0.012325  # 85 % of human13's foot
    points: {r_heel: [-0.0304, -0.039], r_ball: [0.07752, -0.039]}
    com: [0.05396, -0.016059]    # with the toes' mass, human13's foot centre of mass (0.0608, -0.0195)
  - name: r_toes             # ball -> toe tip 0.04408 H (0.29 x foot length)
    parent: r_foot
    joint: r_mtp
    origin: r_ball
    mass_fraction: 0.002175  # 15 % of human13's foot
    points: {r_toe: [0.04408, 0.0]}
    distal: r_toe
    com_fraction: 0.5

  - name: l_thigh
    parent: trunk
    joint: l_hip
    origin: hip
    mass_fraction: 0.100
    points: {l_knee: [0.0, -0.245]}
    distal: l_knee
    com_fraction: 0.433
  - name: l_shank
    parent: l_thigh
    joint: l_knee
    origin: l_knee
    mass_fraction: 0.0465
    points: {l_ankle: [0.0, -0.246]}
    distal: l_ankle
    com_fraction: 0.433
  - name: l_foot             # rear foot: heel 0.2 x 0.152 H behind the ankle, ball 0.71 x 0.152 H from the heel
    parent: l_shank
    joint: l_ankle
    origin: l_ankle
    mass_fraction: 0.012325  # 85 % of human13's foot
    points: {l_heel: [-0.0304, -0.039], l_ball: [0.07752, -0.039]}
    com: [0.05396, -0.016059]    # with the toes' mass, human13's foot centre of mass (0.0608, -0.0195)
  - name: l_toes             # ball -> toe tip 0.04408 H (0.29 x foot length)
    parent: l_foot
    joint: l_mtp
    origin: l_ball
    mass_fraction: 0.002175  # 15 % of human13's foot
    points: {l_toe: [0.04408, 0.0]}
    distal: l_toe
    com_fraction: 0.5

  - name: r_upper_arm        # shoulder -> elbow 0.186 H, hanging along the trunk
    parent: trunk
    joint: r_shoulder
    origin: shoulder
    mass_fraction: 0.028
    points: {r_elbow: [0.0, -0.186]}
    distal: r_elbow
    com_fraction: 0.436
  - name: r_forearm          # forearm + hand: elbow -> grip centre 0.146 H + 0.054 H
    parent: r_upper_arm
    joint: r_elbow
    origin: r_elbow
    mass_fraction: 0.022
    points: {r_hand: [0.0, -0.200]}
    com: [0.0, -0.099572]    # 0.682 x 0.146 H from the elbow
  - name: l_upper_arm
    parent: trunk
    joint: l_shoulder
    origin: shoulder
    mass_fraction: 0.028
    points: {l_elbow: [0.0, -0.186]}
    distal: l_elbow
    com_fraction: 0.436
  - name: l_forearm
    parent: l_upper_arm
    joint: l_elbow
    origin: l_elbow
    mass_fraction: 0.022
    points: {l_hand: [0.0, -0.200]}
    com: [0.0, -0.099572]

# The ground-contact points of the stepping pattern (paper: LH, LT, RH, RT) and the balls of the feet.
foot_points: {LH: l_heel, LT: l_toe, RH: r_heel, RT: r_toe, LB: l_ball, RB: r_ball}

# MuJoCo model settings (validate/mjcf.py).  The paper's masses are points
# with no rotational inertia; MuJoCo needs inertia > 0, so each body gets this
# tiny diagonal inertia (kg m^2), small enough that MuJoCo's dynamics match the
# point-mass dynamics to ~1e-9 m in the ZMP.
# Contact: a sphere of contact_radius centred on each foot point, the floor
# plane contact_radius below y = 0, so that a foot point touches the ground
# exactly when its y is 0, whatever the foot's angle.  Contact parameters are
# near-rigid at these time steps (penetration about 0.2 um; docs/models.md#mjcf).
# Servos: MuJoCo position servos on the ten actuated joints for the replay's
# PD feedback (implicitfast integrator), gains in N m/rad and N m s/rad.
mujoco:
  point_inertia: 1.0e-9      # kg m^2
  contact_radius: 0.005      # m
  contact_solref: [0.002, 1.0]
  toes_contact_solref: [0.0005, 1.0]   # s: the light toes need a stiffer contact (pipeline/model/settings.py)
  contact_solimp: [0.99, 0.999, 0.0005, 0.5, 2.0]
  friction_cone: elliptic    # [elliptic] or pyramidal (MuJoCo's default)
  impratio: 10.0             # [10] frictional / normal impedance: soft friction creeps less (MuJoCo's default 1)
  segment_radius: 0.02       # m, drawn capsules (collide with the floor only: a fall)
  timestep: 0.00025          # s (0.5 ms replays push-250 with 3.1 cm CoP-ZMP RMS, 0.25 ms with 2.1 cm)
  servo_kp: 2000.0           # N m/rad
  servo_kv: 100.0            # N m s/rad
