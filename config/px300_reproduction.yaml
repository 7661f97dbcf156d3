# The controller of `piezo reproduce` (configuration "tuned") on the px300 preset, signal chain
# and quantisation on. Every number is explained in docs/reproduction.md; in short:
/**/controller:
  ros__parameters:
    voltage_min: -7.5    # [V] the amplifier's 0..150 V around its 75 V offset, gain 10
    voltage_max: 7.5
    # PI: the paper's kP = 1.5 and kI = 25 read with the error in sensor volts and the output
    # in actuator volts (0.1 D/A volt each), i.e. 1.5 * 41.67e+3 / 10 V/m, are stable but slow
    # (crossover 2.5 rad/s); kp = 0.3 and ki = 100 in sensor-to-D/A volts are the stiffest PI
    # with margin on this stage: 12501 V/m and 4.167e+6 V/(m s).
    kp: 12501.0
    ki: 4.167e+6
    # Adaptive law eq. (15)-(17), desired-compensation regressor (xm, xm'); initial estimates
    # come from `piezo identify` (written beside the report and merged in by `piezo reproduce`).
    # Seen as a loop: proportional 1 + k1 k2 + beta_3, derivative k1 + k2, integral k1 beta_3.
    regressor: desired
    k1: 600.0            # [1/s] derivative 610 1/s; with beta_3 the integral gain 1.2e8 1/s^3
    k2: 10.0             # [1/s] z2 damping of eq. (22); 2..30 move no RMS figure by 3 %
    beta_k: 0.0          # KE_hat stays at its identified value (eq. (16) off)
    beta_0: 1.0e+5       # [1/s^2] the printed value: learns the friction level in about 1 s
    beta_1: 0.0
    beta_2: 0.0
    beta_3: 2.0e+5       # [1/s^2] the lumped load theta3: the law's integral action
    leakage: 0.3         # [1/s] stops theta0_hat drifting (unbounded without it, see the doc)
    sgn_width: 1.0e-3    # [m/s] sgn(xm') boundary layer: saturated on square edges, not on sines
    velocity_cutoff: 1000.0  # [Hz] no lag at the 170-200 Hz resonance the derivative must damp
