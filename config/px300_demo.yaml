# Closed-loop demo on the px300 preset (signal chain on): the gains the README's demo and the
# ROS tests use. All values SI; the controller's command is the D/A voltage (-10..+10 V).
# Load with: --ros-args --params-file config/px300_demo.yaml
# The wildcard node names apply in any namespace, so /x/controller and /y/controller share them.

/**/plant:
  ros__parameters:
    preset: px300
    rate: 1000.0

/**/reference_generator:
  ros__parameters:
    waveform: sine
    amplitude: 50.0e-6   # [m], +/-50 um as in the paper's Fig. 9
    offset: 0.0          # [m]
    frequency: 1.0       # [Hz]
    # Every reference still goes out at 1 kHz, each its own message, 25-30 ms before its
    # instant; the generator wakes every 5 ms to send them. On a host that wakes threads
    # slowly its 1 kHz wake-ups cost it 20-25 % of a CPU, and without them three processes
    # left about a quarter fewer samples without their command (docs/performance.md). 30 ms
    # covers the controller's command forecast (forecast_horizon): it predicts on the
    # references it has.
    preview: 0.03          # [s]
    publish_period: 0.005  # [s]

/**/controller:
  ros__parameters:
    # The best controller of docs/control.md: the adaptive law with the LuGre friction
    # feedforward and the learning on top. `mode: pi` with `feedforward: none` (or hysteresis)
    # and `learning: none` gives the plain PI loop below; PI refuses `feedforward: lugre`.
    mode: adaptive
    # The amplifier's 0..150 V is +/-7.5 V of command around its 75 V offset: beyond that the
    # stage only saturates, so the limits stop there and the integrator cannot wind up.
    voltage_min: -7.5
    voltage_max: 7.5
    # PI in the paper's signal domain, rescaled to SI by the sensor's 41.67e+3 V/m:
    # kp = 0.3 V/V -> 12501 V/m, ki = 100 V/(V s) -> 4.167e+6 V/(m s). The printed kP = 1.5 is
    # a loop gain of 1.5 on a stage that settles within one 1 ms sample, so it oscillates
    # (docs/reproduction.md); 0.3 is the largest value that keeps a good margin.
    kp: 12501.0
    ki: 4.167e+6
    # Adaptive law eq. (15)-(17). Initial estimates are the nominal px300 values of eq. (10):
    # KE = K_E * 10 (amplifier) / m, theta0 = fc / m, theta1 = k / m, theta2 = sigma2 / m.
    ke_initial: 10.431
    theta0_initial: 8.149
    theta1_initial: 651958.0
    theta2_initial: 16.299
    theta3_initial: 0.0
    # The printed k1 = 11, k2 = 110 give a closed-loop stiffness of (1 + k1 k2) = 1211 1/s^2
    # against a stage stiffness k/m of 6.5e+5 1/s^2: the hysteresis force then moves the stage by
    # millimetres. The law as printed cancels the spring with theta1_hat x1 from the latest
    # sample, which goes unstable with 3 samples of command delay (a loaded machine); the
    # desired-compensation regressor (xm, xm' in place of x1, x2) leaves the spring in place and
    # holds with 6. With it, an offline sweep picked k1 = 300, k2 = 100 (stiffness 3e+4 1/s^2 on
    # top of the spring) and a sgn boundary layer of 1 mm/s, above the velocity estimate's noise.
    # k2 = 50: the loop must hold when a command comes a sample late (a loaded machine, a
    # hardware driver's transport). With k2 100 or more it ran away at the limits under one
    # sample of delay; at 50 it stays bounded, and the learning below does the tracking.
    regressor: desired
    k1: 300.0
    k2: 50.0
    beta_k: 0.0
    beta_0: 1.0e+4
    beta_1: 0.0
    beta_2: 0.0
    beta_3: 1.0e+5
    sgn_width: 1.0e-3    # [m/s] boundary layer of sgn
    # Leakage (sigma-modification) pulls each theta_hat back towards its initial value with a
    # 5 s time constant, so that theta0_hat does not drift under sensor noise and load cycles
    # (docs/safety.md, the 30-minute run).
    leakage: 0.2         # [1/s]
    # [Hz] low-pass of the velocity estimate x2. At 100 Hz it and the loop's 1.5 samples of
    # delay leave the 170 Hz mode almost undamped: the +/-50 um sine's error rang at 140-190 Hz
    # without repeating, which no learning removes. 450 Hz leaves least of it with the
    # learning filter below.
    velocity_cutoff: 450.0
    # The layers around the law, each switched live (the demo turns them on one by one).
    # Friction feedforward eq. (H3)-(H4): the LuGre friction of the stage's measured motion,
    # fitted (piezo_control.analysis.identify.fit_lugre) to an open-loop record of 1 Hz command
    # sines of 7 V then 3 V, the first second left out: command fit RMS 1.3 mV; px300's own
    # values are 46875 V/m, 0.781 V, 0.938 V and 1e-4 m/s. Slow sines do not show the bristles'
    # damping (fitted 0). It replaces the law's sgn friction term; after a step the stage
    # rings and its friction relaxes, which the hysteresis model below cannot know (learning
    # off: the square 512 nm against 3346 nm with it).
    feedforward: lugre
    feedforward_bristle_stiffness: 46952.0  # [V/m]
    feedforward_bristle_damping: 0.0        # [V s/m]
    feedforward_coulomb: 0.7864             # [V]
    feedforward_stiction: 0.9558            # [V]
    feedforward_stribeck_velocity: 1.023e-4  # [m/s]
    # Hysteresis feedforward eq. (H1) (`feedforward: hysteresis`; the PI rows of
    # docs/control.md use it): an inverse Prandtl-Ishlinskii model of px300 fitted by least
    # squares (fit_hysteresis) to the same record: command fit RMS 14 mV. Eight play operators
    # of radii 0, 4.3, ..., 30.1 um span the +/-50 um loop's width. Under the adaptive law the
    # law's own spring feedforward theta1_initial/ke_initial comes off w_0.
    feedforward_radius: 4.3e-6      # [m]
    # [s] No lead: with the learning on, the feedforward one sample ahead left the square
    # 100 nm worse (it steps before the law's reference does at each edge).
    feedforward_lead: 0.0
    feedforward_bias: 0.00128       # [V]
    feedforward_weight_0: 138358.2  # [V/m]
    feedforward_weight_1: -33074.4
    feedforward_weight_2: -15840.4
    feedforward_weight_3: -11377.6
    feedforward_weight_4: -5776.6
    feedforward_weight_5: -5590.0
    feedforward_weight_6: 3787.1
    feedforward_weight_7: -7993.9
    # Learning eq. (L1)-(L4), its period from the reference generator (0). The learning
    # filter eq. (L4) inverts the loop's resonance from the law's reference to the position
    # (a peak of 5-9 at 195-230 Hz on px300 and its +/-20 % stages): with it Q may pass the
    # learning up to 225 Hz, where the ringing after the square's 10 ms edges and the
    # triangle's corners lies (Q at 100 Hz without the filter left 532 nm on the square).
    # Gain 0.45: with k2 50 the mode is less damped, and at 0.6 or more the +/-50 um sine on
    # the stages of 20 % more mass or less stiffness (a lower mode, away from the filter's)
    # kept 100-190 nm of ringing; 0.45 rather than 0.5 with the friction feedforward keeps
    # every stage's square within 2x of px300's at 13, 20 and 30 s. One sample of lead
    # matches the loop's delay; 30 um bounds the correction.
    learning: repetitive
    learning_period: 0.0      # [s]
    learning_gain: 0.45
    learning_lead: 0.001      # [s]
    learning_cutoff: 225.0    # [Hz]
    learning_bound: 30.0e-6   # [m]
    learning_filter_frequency: 200.0  # [Hz]
    learning_filter_damping: 0.18
    # Eq. (L5): while learning, the adaptation about 5x slower than beta_0, beta_3 above: with the
    # learning passing up to 225 Hz the estimates, driven by z2 against the shaped reference,
    # wandered at a few Hz from period to period (an error no learning removes); without
    # theta3's adaptation at all the +/-20 % gain and stiffness stages diverged.
    learning_adaptation: 0.21
    # No notch: at 170 Hz it helped the square without learning but its phase moved the
    # resonance to 140-160 Hz and brought the non-repeating ringing back on the sines.
    notch_frequency: 0.0      # [Hz]
    # Eq. (P1): every 10 ms the commands predicted for the next 30 ms go to the plant, which
    # steps on them while a command is late (the controller's process stalled); the reference
    # generator's preview above covers them.
    forecast_horizon: 0.03    # [s]
    forecast_period: 0.01     # [s]
