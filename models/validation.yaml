# Checks of `gaitzmp validate` (validate/compare.py) and their default thresholds, as data: the scenario
# schema reads the keys (a scenario's `validation` section overrides them), the physics package the values.
# null: `required_friction` defaults to the scenario's ground friction; .inf: reported, not a pass/fail check.
zmp_inverse_max_err_m: 1.0e-6         # MuJoCo inverse-dynamics ZMP vs ours, at samples and on a 1 ms grid [m]
cop_zmp_rms_m: 0.02                   # replay: CoP vs planned ZMP, both 20 Hz filtered alike, RMS [m]
cop_zmp_rms_single_support_m: 0.01
cop_zmp_rms_double_support_m: 0.03
cop_zmp_max_m: 0.15
grf_rms_rel_err: 0.25                 # ground reaction vs planned, both filtered, RMS relative
root_drift_m: 0.05                    # pelvis position at the end vs planned [m]
tracking_max_err_rad: 0.1             # largest joint tracking error [rad]
slip_max_m: 0.01                      # largest slide of a stance point within a stage [m]
required_friction: null               # largest |F_t| / F_n of the filtered ground reaction
fell: false
replay_completed: true
cop_zmp_rms_unfiltered_m: .inf        # reported only: the raw CoP vs the raw planned ZMP
joint_range_excess_rad: 1.0e-3        # the plan, at the replay's steps: largest excursion past a joint's range [rad]
replay_joint_range_excess_rad: .inf   # reported only: the same of the replayed motion (MuJoCo's limits are off)
contact_friction_max: .inf            # reported only: largest |F_t / F_n| of one contact
