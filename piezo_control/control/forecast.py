"""Command forecast, eq. (P1): with each command the controller predicts the commands of the
samples after it, and the plant steps on that prediction while a command is late, as in
packetized predictive control over a network that delays or drops packets (Bemporad, "Predictive
control of teleoperated systems with time-varying delays", CDC 1998; Quevedo and Nesic,
"Input-to-state stability of packetized predictive control over unreliable networks", IEEE TAC
2011).

    (P1)  u^_k+j = step(s^_k+j-1, r_k+j, x1 = xm_k+j),  j = 1..N,  s^_k = s_k

Each predicted command is the law's own step (:func:`.step.forecast_commands`) from the state
the one before it left, on the reference of that sample and a displacement on that reference:
the commands of a stage that tracks. Nothing is learned from it. The references come from the
generator's preview (:meth:`.reference_buffer.ReferenceBuffer.ahead`); past the newest the last is
advanced by at most MAX_EXTRAPOLATION and then held, as the controller does with a late one.
(Not the latest error kept: a loop that does not track its reference, PI behind the notch on a
fast sweep, would amplify the error it imagines.)

Why: a process that gets no CPU for some ms (a host's stall) leaves the stage on the last command
while the reference runs on; on a 10 Hz triangle that is micrometres. Stepping on the forecast,
the stage follows what the controller would have commanded had its samples been on time.
N = ``forecast_horizon`` / period. A forecast follows a command every ``forecast_period`` only:
one from up to 10 ms before a stall predicts it about as well (offline: docs/control.md), at a
tenth of the messages. In lockstep nothing is late and no forecast is made.
"""

from piezo_control.params.forecast import ForecastConfig

__all__ = ["ForecastConfig"]
