# JVRC-1 (AIST/LIRMM virtual HRP-class humanoid), third-party test data, BSD 2-Clause.
# Reached from ../shared/robots/jvrc1 beside the checkout; never copied into the project.
name: jvrc1
mjcf: ../../../shared/robots/jvrc1/xml/scene.xml
base_body: PELVIS_S
contacts:
  - name: right_foot
    sensor_body: R_ANKLE_P_S        # the foot; the sensor sits at the ankle axes
    site: rf_force
    force_sensor: RightFootForceSensor_fsensor
    torque_sensor: RightFootForceSensor_tsensor
    sole_center: [0.03, 0.0, -0.1]  # m, foot frame; measured from the collision mesh's AABB
    sole_half_extent: [0.11, 0.05]
  - name: left_foot
    sensor_body: L_ANKLE_P_S
    site: lf_force
    force_sensor: LeftFootForceSensor_fsensor
    torque_sensor: LeftFootForceSensor_tsensor
    sole_center: [0.03, 0.0, -0.1]
    sole_half_extent: [0.11, 0.05]
# Half sitting: about -19 N·m on each knee in double support (DESIGN.md section 6).
posture:
  R_HIP_P: -0.45
  R_KNEE: 0.9
  R_ANKLE_P: -0.45
  L_HIP_P: -0.45
  L_KNEE: 0.9
  L_ANKLE_P: -0.45
  R_SHOULDER_P: -0.6
  L_SHOULDER_P: -0.6
  R_SHOULDER_R: -0.25
  L_SHOULDER_R: 0.25
  R_ELBOW_P: -0.8
  L_ELBOW_P: -0.8
groups:
  legs: ["[RL]_HIP_[PRY]", "[RL]_KNEE", "[RL]_ANKLE_[PR]"]
  torso: ["WAIST_[YPR]"]
  head: ["NECK_[YRP]"]
  arms: ["[RL]_SHOULDER_[PRY]", "[RL]_ELBOW_[PY]", "[RL]_WRIST_[RY]"]
  hands: ["[RL]_UTHUMB"]
# Stiff position gains; the model's armature (0.05-0.2 kg m^2) keeps explicit PD stable at 1 ms.
gains:
  legs: {kp: 1500, kd: 30}
  torso: {kp: 1000, kd: 20}
  head: {kp: 100, kd: 2}
  arms: {kp: 300, kd: 6}
  hands: {kp: 5, kd: 0.1}
# JVRC-1's motors are unlimited in the MJCF; these are HRP-class limits.
torque_limits: {legs: 250, torso: 200, head: 30, arms: 80, hands: 10}
knees: [R_KNEE, L_KNEE]
hips: [R_HIP_P, L_HIP_P]
load_bodies: [R_ELBOW_P_S, L_ELBOW_P_S]
