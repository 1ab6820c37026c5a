"""Every physical default of easdst, in one place (SPEC section 3).

These are the *defaults* of the instance schema (:mod:`easdst.schema`); every one of them is an
instance parameter, so a file can override it. Values marked **[paper]** come from the source
study; values marked **[chosen]** are ours, because the source does not publish them.

Power model (Eq 25-28), TurtleBot3 burger
-----------------------------------------
P_r = P_s + P_act, P_act = P_standby + sum_wheels(sigma0 + sigma1*thetadot^2 + sigma2*|thetadot|)
+ sigma3*m, with thetadot the wheel speed (rad/s) and m the robot plus payload mass (kg).

The source fitted sigma0..sigma3 and P_standby by least squares but does not print them. We chose
values that give the order of magnitude a TurtleBot3 burger shows on a power meter: its two
Dynamixel XL430 motors draw roughly 0.3-0.5 W each while cruising, so a cruising robot draws
about 7.3 W next to its 6.357 W static draw (compute board, LiDAR, radio). With these values:

* cruising empty at 0.22 m/s (thetadot = 6.67 rad/s): P_act = 0.98 W, P_r = 7.34 W;
* each kilogram of payload adds sigma3 = 0.06 W;
* turning in place at 2.84 rad/s (thetadot = 6.89 rad/s on each wheel): P_act = 1.01 W,
  P_r = 7.37 W.

Harvesting (Eq 31)
------------------
Six 10,000-lumen LED bulbs on a 4 m ceiling [paper]; the panel sits on top of the robot at
0.2 m [chosen: burger height 0.192 m]; a bulb is a Lambertian emitter facing down [chosen], so
its luminous intensity is I(theta) = (Phi / pi) cos(theta) and the illuminance on a horizontal
panel at distance d and height difference h is E = (Phi / pi) h^2 / d^4 lux. Lux convert to
W/m^2 through the luminous efficacy of a white LED spectrum, 320 lm/W [chosen; typical values
are 280-350]. A 20 cm^2 panel [paper] at 11 % efficiency [paper: 8-14 %, midpoint] behind an
MPPT stage of F = 0.95 [chosen] then harvests about **0.17 mW** under a bulb and about 0.026 mW
in the darkest corner: four to five orders of magnitude below the ~7.3 W the robot draws.
"""

from __future__ import annotations

# --------------------------------------------------------------- robot platform [paper]
MAX_SPEED_M_S = 0.22
"""TurtleBot3 burger top linear speed (m/s) [paper]."""
MAX_OMEGA_RAD_S = 2.84
"""TurtleBot3 burger top angular speed (rad/s) [paper]."""
SPEED_M_S = 0.22
"""Cruising speed used for planning (m/s) [chosen: the top speed]."""
OMEGA_RAD_S = 2.84
"""Turning speed used for planning (rad/s) [chosen: the top speed]."""
WHEEL_RADIUS_M = 0.033
"""Wheel radius (m) [paper]."""
AXLE_TRACK_M = 0.160
"""Distance between the two wheels (m) [paper]."""
ROBOT_MASS_KG = 1.0
"""Mass of the burger without payload (kg) [chosen: ROBOTIS datasheet, 1 kg]."""
ROBOT_RADIUS_M = 0.15
"""Clearance kept between the robot's centre and any shelf or wall (m) [chosen: the burger
footprint is 0.138 m x 0.178 m, so its circumscribed radius is 0.112 m, plus a margin]."""
PANEL_HEIGHT_M = 0.2
"""Height of the solar panel above the floor (m) [chosen]."""

# --------------------------------------------------------------- power model (Eq 25-28)
STATIC_POWER_W = 6.357
"""Mean static power P_s (W) [paper, Fig 7]."""
STATIC_POWER_SD_W = 0.343
"""Standard deviation of P_s (W), for the stochastic simulator [paper, Fig 7]."""
STANDBY_POWER_W = 0.20
"""Motors' standby power P_standby (W) [chosen]."""
SIGMA0_W = 0.05
"""sigma0: constant loss per active wheel (W) [chosen]."""
SIGMA1_W_S2 = 0.004
"""sigma1: copper-loss coefficient, W per (rad/s)^2 per wheel [chosen]."""
SIGMA2_W_S = 0.02
"""sigma2: friction coefficient, W per rad/s per wheel [chosen]."""
SIGMA3_W_KG = 0.06
"""sigma3: rolling-resistance coefficient, W per kg of robot plus payload [chosen]."""
N_WHEELS = 2
"""Active wheels of a TurtleBot3 [paper]."""

# --------------------------------------------------------------- task handling
T_PICK_S = 10.0
"""Time to pick up a load at a shelf (s) [chosen]; only static power runs meanwhile."""
T_DROP_S = 10.0
"""Time to drop a load at a sorting station (s) [chosen]; only static power runs meanwhile."""

# --------------------------------------------------------------- battery and charger [paper]
BATTERY_WH = 20.0
"""Battery capacity E_max (Wh) [paper]."""
FULL_CHARGE_S = 1350.0
"""Time of a full charge from 0 to E_max at the paper's charger (s) [paper, Fig 13]."""
CHARGER_POWER_W = BATTERY_WH * 3600.0 / FULL_CHARGE_S
"""Charger power (W): the paper's 20 Wh in 1350 s, 53.33 W."""
CHARGER_CAPACITY = 2
"""Robots the paper's charger serves at once [paper]."""

# --------------------------------------------------------------- lighting (Eq 31)
BULB_LUMENS = 10_000.0
"""Luminous flux of one LED bulb (lm) [paper]."""
N_BULBS = 6
"""Bulbs in the paper warehouse [paper]."""
CEILING_HEIGHT_M = 4.0
"""Height of the bulbs (m) [paper]."""
LUMINOUS_EFFICACY_LM_W = 320.0
"""Lumens per optical watt of a white LED spectrum, to turn lux into W/m^2 [chosen]."""
PANEL_AREA_CM2 = 20.0
"""Solar panel area (cm^2) [paper]."""
PANEL_EFFICIENCY = 0.11
"""Panel efficiency [paper: 8-14 %; midpoint]."""
PANEL_EFFICIENCY_RANGE = (0.08, 0.14)
"""Range of panel efficiency reported by the source (for the stochastic simulator)."""
MPPT_EFFICIENCY = 0.95
"""MPPT efficiency F of Eq 31 [chosen]."""

# --------------------------------------------------------------- units of the compiled data
DS_PER_S = 10
"""Deciseconds per second (compiled time unit)."""
MJ_PER_J = 1000
"""Millijoules per joule (compiled energy unit)."""
J_PER_WH = 3600.0
"""Joules per watt-hour."""
