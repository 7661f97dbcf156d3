# The closed-loop demo on the px300 preset, signal chain on: the best controller of
# docs/control.md (adaptive law + LuGre friction feedforward + learning), which `piezo demo`,
# `piezo bench control|tracking` and the ROS tests start. SI units; the command is D/A volts.
# docs/control.md, "Why the demo's values", gives the reasons. Load with:
#   --ros-args --params-file config/px300_demo.yaml   (the /**/ names match any namespace)

/**/plant:
  ros__parameters:
    preset: px300        # stage model calibrated to the PX300 data sheet
    rate: 1000.0         # [Hz] sample rate (the default)

/**/reference_generator:
  ros__parameters:
    waveform: sine
    amplitude: 50.0e-6   # [m] +/-50 um, the paper's Fig. 9
    offset: 0.0          # [m]
    frequency: 1.0       # [Hz]
    preview: 0.03          # [s] each reference sent this early: covers forecast_horizon
    publish_period: 0.005  # [s] wake-up period (1 kHz wake-ups cost a slow host: performance.md)

/**/controller:
  ros__parameters:
    mode: adaptive       # the law, eq. (15)-(17); `pi` needs feedforward none or hysteresis
    voltage_min: -7.5    # [V] the amplifier's 0 V (75 V offset, gain 10)
    voltage_max: 7.5     # [V] the amplifier's 150 V
    kp: 12501.0          # [V/m] PI: 0.3 V/V x the sensor's 41.67e3 V/m (margin at the mode)
    ki: 4.167e+6         # [V/(m s)] PI: 100 V/(V s) x 41.67e3 V/m
    ke_initial: 10.431            # [m/(s^2 V)] px300's K_E x 10 (amplifier) / m, eq. (10)
    theta0_initial: 8.149         # [m/s^2] px300's fc / m
    theta1_initial: 651958.0      # [1/s^2] px300's k / m
    theta2_initial: 16.299        # [1/s] px300's sigma2 / m
    theta3_initial: 0.0           # [m/s^2] no load
    regressor: desired   # phi from (xm, xm'): holds with 6 samples of delay (measured: not 3)
    k1: 300.0            # [1/s] error gain, offline sweep on px300
    k2: 50.0             # [1/s] damping gain: 100 ran away with commands a sample late
    beta_k: 0.0          # [1/(s^2 V^2)] KE_hat fixed
    beta_0: 1.0e+4       # [1/s^2] friction rate, offline sweep on px300
    beta_1: 0.0          # [1/(m^2 s^2)] stiffness estimate fixed
    beta_2: 0.0          # [1/m^2] viscous estimate fixed
    beta_3: 1.0e+5       # [1/s^2] load rate (the law's integral action), offline sweep on px300
    sgn_width: 1.0e-3    # [m/s] boundary layer of sgn, above the velocity estimate's noise
    leakage: 0.2         # [1/s] estimates relax to their initial values over 5 s (drift)
    velocity_cutoff: 450.0  # [Hz] velocity estimate's low-pass, tuned on px300 with the learning
    feedforward: lugre   # eq. (H3)-(H4), the friction of the measured motion
    # fit_lugre to px300's open-loop 1 Hz sines of 7 and 3 V (true 46875, 7.8, 0.781, 0.938, 1e-4)
    feedforward_bristle_stiffness: 46952.0   # [V/m] s0, fitted
    feedforward_bristle_damping: 0.0         # [V s/m] s1, fitted (slow sines do not show it)
    feedforward_coulomb: 0.7864              # [V] fc, fitted
    feedforward_stiction: 0.9558             # [V] fs, fitted
    feedforward_stribeck_velocity: 1.023e-4  # [m/s] vs, fitted
    # eq. (H1) for `feedforward: hysteresis`: fit_hysteresis on the same sines (14 mV RMS)
    feedforward_radius: 4.3e-6      # [m] r: eight plays of 0..30.1 um span the +/-50 um loop
    feedforward_lead: 0.0           # [s] random search on px300 (a sample ahead: square worse)
    feedforward_bias: 0.00128       # [V] b, fitted
    feedforward_weight_0: 138358.2  # [V/m] w_0, fitted, less the law's theta1/ke spring term
    feedforward_weight_1: -33074.4  # [V/m] w_1..w_7, fitted
    feedforward_weight_2: -15840.4
    feedforward_weight_3: -11377.6
    feedforward_weight_4: -5776.6
    feedforward_weight_5: -5590.0
    feedforward_weight_6: 3787.1
    feedforward_weight_7: -7993.9
    learning: repetitive      # eq. (L1)-(L5)
    learning_period: 0.0      # [s] 0: the reference generator's period
    learning_gain: 0.45       # gamma, random search on px300 and its +/-20 % stages
    learning_lead: 0.001      # [s] one sample, the loop's delay
    learning_cutoff: 225.0    # [Hz] Q, about the loop's 195-230 Hz resonance (random search)
    learning_bound: 30.0e-6   # [m] B, a margin on the correction
    learning_filter_frequency: 200.0  # [Hz] f_L of eq. (L4), inverts the loop's resonance
    learning_filter_damping: 0.18     # zeta_L of eq. (L4), random search
    learning_adaptation: 0.21 # kappa of eq. (L5), random search (estimates wander at 1)
    notch_frequency: 0.0      # [Hz] no notch: with the learning it moves the resonance
    forecast_horizon: 0.03    # [s] eq. (P1): a 20 ms stall just before a forecast covered
    forecast_period: 0.01     # [s] a forecast every 10 ms: a tenth of the messages
