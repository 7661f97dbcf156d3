# The controller of `piezo reproduce` (configuration "tuned") on the px300 preset, signal chain
# and quantisation on; initial estimates come from `piezo identify`, merged in by `piezo
# reproduce`. docs/reproduction.md ("`tuned`") explains every number.
/**/controller:
  ros__parameters:
    voltage_min: -7.5    # [V] the amplifier's 0 V (75 V offset, gain 10)
    voltage_max: 7.5     # [V] the amplifier's 150 V
    kp: 12501.0          # [V/m] 0.3 sensor-to-D/A volts: the stiffest PI with margin
    ki: 4.167e+6         # [V/(m s)] 100 in the same units
    regressor: desired   # eq. (15), (17) from (xm, xm')
    k1: 600.0            # [1/s] offline sweep on px300 (with beta_3 the integral action)
    k2: 10.0             # [1/s] z2 damping; 2..30 move no RMS figure by 3 %
    beta_k: 0.0          # KE_hat stays at its identified value
    beta_0: 1.0e+5       # [1/s^2] the printed value
    beta_1: 0.0          # theta1_hat stays at its identified value
    beta_2: 0.0          # theta2_hat stays at its identified value
    beta_3: 2.0e+5       # [1/s^2] the load estimate's rate, offline sweep on px300
    leakage: 0.3         # [1/s] keeps theta0_hat from drifting, offline sweep
    sgn_width: 1.0e-3    # [m/s] sgn(xm') boundary layer: saturated on square edges, not on sines
    velocity_cutoff: 1000.0  # [Hz] no lag at the 170-200 Hz resonance the derivative damps
