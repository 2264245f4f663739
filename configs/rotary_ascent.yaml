# The paper's Monte Carlo study (Section 4, Figs 7-8): how likely is a rotary limit cycle
# of the LOX slosh during ascent, and does the traditional pendulum analog predict it?
# 1000 dispersed draws of the representative booster, each flown to first-stage burnout
# with the linear pendulum and with the improved Bauer model (split damping, Eqs 22-27) on
# identical dispersed values. The LOX tank has about 1 % radial (baffle) damping and only
# smooth-wall tangential damping; the yaw doublet leaves energy in the tank ahead of the
# slosh-control coupling (the paper's mechanism, "a guidance maneuver occurring some 20
# seconds prior to the onset").
#
#   delta-sim campaign configs/rotary_ascent.yaml --out results/rotary_ascent --workers 8
#   delta-sim campaign configs/rotary_ascent.yaml --out results/rotary_ascent --resume
#   delta-sim replay results/rotary_ascent --run ID --plot runID.png
#
# About 0.04 s of CPU per flight on one core: 2000 flights, ~1.5 CPU-minutes (about 50 s wall
# with --workers 2 on the 2-core box: docs/vehicle.md section 8).
# Format and every option: docs/campaigns.md. Units are in the key names (SI).
#
# Results and their reading: docs/study.md. Two things to know before using this file: it flies
# the vehicle file's static autopilot.pd, not the designed autopilot that the linear
# slosh-control analysis (docs/control.md) describes, and it sets the kick angle to 3.0 deg,
# half the vehicle's 6 deg. configs/rotary_ascent_marginal.yaml is the documented variant
# (designed autopilot, lognormal LOX zeta_r, kick relative to the file). This file is kept as it
# was so that its published numbers stay reproducible.
name: rotary_ascent
description: >-
  LOX rotary-slosh likelihood, pendulum vs improved Bauer model: slosh damping, nonlinear
  spring, modal frequency and mass, guidance manoeuvre, propulsion, autopilot and wind
  dispersions.
vehicle: ../vehicles/representative_booster.yaml
draws: 1000
seed: 19660815
duration_s: null            # to first-stage burnout (about 159 s nominal)
dt_s: 0.005
models: [pendulum, bauer_split]
autopilot: file             # the file's static autopilot.pd (see the header; the published numbers
                            # of docs/study.md were flown so, and autopilot.pd is dispersed below)
chunk_size: 8

output:
  sample_rate_hz: 20.0
  history_rate_hz: 10.0
  keep_histories: flagged   # rotary, unstable, diverged or failed in either model

detection:                  # sized for the 1.83 m tanks (slosh period 1.0-1.7 s)
  window_s: 5.0
  min_duration_s: 15.0
  swirl_min: 0.8
  axis_ratio_min: 0.6
  amplitude_change_max: 0.1
  min_amplitude_rel: 0.001  # 1.8 mm: smaller motion is not judged rotary
  growth_window_s: 20.0
  growth_rate_min_1_s: 0.05
  growth_fit_r2_min: 0.9
  growth_min_amplitude_rel: 0.005  # 9 mm: growth from rest below this is forced response
  divergence_rel: 1.0

dispersions:
  # --- LOX tank (the study's subject)
  - path: tanks.lox.zeta_r          # radial damping from one light ring baffle: ~1 %
    dist: truncnormal
    mean: 0.01
    std: 0.004
    low: 0.001
    high: 0.03
  - path: tanks.lox.zeta_t          # tangential: smooth wall, ~1e-4 (Eqs 28-29 for LOX)
    dist: lognormal
    median: 1.0e-4
    sigma_ln: 0.5
  - path: tanks.lox.alpha_s         # Bauer's nonlinear spring parameter, nominal 2/3
    dist: uniform
    low: 0.5
    high: 0.85
  - path: tanks.lox.frequency_scale # modal frequency (Eq 1) uncertainty, 3 % (1 sigma)
    dist: truncnormal
    mean: 1.0
    std: 0.03
    low: 0.9
    high: 1.1
  - path: tanks.lox.mass_scale      # slosh mass (Eq 3) uncertainty, 5 % (1 sigma)
    dist: truncnormal
    mean: 1.0
    std: 0.05
    low: 0.85
    high: 1.15
  # --- fuel tank
  - path: tanks.fuel.zeta_r
    dist: truncnormal
    mean: 0.005
    std: 0.0015
    low: 0.001
    high: 0.015
  - path: tanks.fuel.alpha_s
    dist: uniform
    low: 0.5
    high: 0.85
  - path: tanks.fuel.frequency_scale
    dist: truncnormal
    mean: 1.0
    std: 0.03
    low: 0.9
    high: 1.1
  # --- guidance: the yaw doublet (time, size and length correlated: a later manoeuvre
  #     is a little larger and longer; rho = 0.3 and 0.2)
  - paths: [guidance.manoeuvres.0.start_s, guidance.manoeuvres.0.amplitude_deg, guidance.manoeuvres.0.duration_s]
    dist: mvnormal
    mean: [12.0, 1.0, 4.0]
    cov:
      - [4.0,  0.12, 0.2]
      - [0.12, 0.04, 0.0]
      - [0.2,  0.0,  0.25]
  - path: guidance.pitch_program.kick_angle_deg
    dist: normal
    mean: 3.0
    std: 0.15
  # --- propulsion and control
  - path: engines.thrust_vac_n      # 1 % (1 sigma) thrust dispersion, relative to nominal
    dist: normal
    apply: scale
    mean: 1.0
    std: 0.01
  - path: engines.isp_vac_s
    dist: normal
    apply: offset
    mean: 0.0
    std: 1.0
  - path: engines.actuator_bandwidth_rad_s
    dist: uniform
    low: 25.0
    high: 35.0
  - path: autopilot.pd.bandwidth_rad_s
    dist: truncnormal
    mean: 1.5
    std: 0.1
    low: 1.2
    high: 1.8
  - path: autopilot.pd.damping_ratio
    dist: truncnormal
    mean: 0.7
    std: 0.05
    low: 0.55
    high: 0.85
  # --- environment: the jet-stream peak (12 km) east wind
  - path: wind.east_m_s.4
    dist: normal
    mean: 45.0
    std: 10.0
