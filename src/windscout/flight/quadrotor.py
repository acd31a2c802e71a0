"""The rotorpy vehicle of the paper's drone class: a 1.5 kg quadrotor that cruises at 22 m/s
into a 10 m/s wind (32 m/s airspeed), and its power from rotor speeds.

Where the numbers come from. rotorpy ships the AscTec Hummingbird (0.5 kg; its parameters are
identified in flight, sources in `rotorpy/vehicles/hummingbird_params.py`) and PX4's SIH quad
(k_d = 0: no rotor drag, so upwind and downwind legs cost almost the same). The paper's drone
is a DJI Phantom 4-class quadrotor (1.38 kg, 350 mm diagonal, 9.4-inch propellers, 89.2 Wh).
`paper_quad_params` scales the Hummingbird geometrically to `mass_kg` = 1.5 kg: lengths by
L = (1.5 / 0.5)^(1/3) = 1.44 (arm 0.245 m, rotor radius 0.144 m), areas by L² (frame drag
c_D = 0.5e-2 · L² = 0.0104 N/(m/s)²), inertias by m·L² (= L⁵) and the thrust coefficient by
L⁴ (constant tip speed: T ∝ ρ A (ωR)²). Three numbers are set from physics instead:

- k_m (reaction torque, N·m/(rad/s)²): from momentum theory, so that hover shaft power is the
  ideal induced power T^(3/2)/√(2ρA) per rotor over a figure of merit of 0.6 (a good small
  propeller; the Hummingbird's own k_m gives 0.35);
- k_d (rotor drag, the H-force k_d·ω·v_air per rotor): so that 4 k_d ω_hover / m = 0.2 s⁻¹,
  the linear drag per unit mass (the Hummingbird's is 0.45 s⁻¹, too strong for 32 m/s
  airspeed within 60° of tilt). Nonzero k_d is what makes a headwind cost more than a
  tailwind in rotorpy: thrust is k_eta·ω², power k_m·ω³, so only drag that needs thrust
  costs power;
- k_z (induced inflow) and k_h (translational lift) are 0: rotorpy's linear and quadratic
  fits are identified below 5 m/s; scaled to 22-32 m/s they cancel or double the hover
  thrust.

Motors: τ_m = 0.02 s (9-inch propellers; the Hummingbird's 0.005 s, PX4 SIH 0.05 s) and
ω_max = √3·ω_hover (a thrust-to-weight of 3). Initial rotor speeds are the hover speed
`hover_rotor_speed(params)`, not rotorpy's default (the Crazyflie's 1788.53 rad/s).

Power: rotorpy's rotor i makes thrust k_eta·ω_i² and reaction torque k_m·ω_i², so its shaft
(aerodynamic) power is torque × speed, k_m·ω_i³; `electrical_power_w` divides the sum by the
motor-and-ESC efficiency (`MOTOR_EFFICIENCY` = 0.75: ~0.8 motor × ~0.95 ESC).
"""

from __future__ import annotations

from typing import Any

import numpy as np

GRAVITY_MPS2 = 9.81  # rotorpy's g
AIR_DENSITY_KGM3 = 1.225
MOTOR_EFFICIENCY = 0.75  # electrical -> shaft power (motor ~0.8 x ESC ~0.95)
VEHICLE_NAME = "paper-quad"

# The Hummingbird's identified parameters (rotorpy/vehicles/hummingbird_params.py).
_HB_MASS_KG = 0.5
_HB_ARM_M = 0.17
_HB_ROTOR_RADIUS_M = 0.10
_HB_INERTIA_KGM2 = (3.65e-3, 3.68e-3, 7.03e-3)
_HB_FRAME_DRAG = (0.5e-2, 0.5e-2, 1e-2)  # c_Dx, c_Dy, c_Dz, N/(m/s)²
_HB_K_ETA = 5.57e-06  # N/(rad/s)²
_HB_ATTITUDE_GAINS = (544.0, 46.64)  # kp_att, kd_att

FIGURE_OF_MERIT = 0.6
ROTOR_DRAG_PER_MASS = 0.2  # 4 k_d ω_hover / m, 1/s
THRUST_TO_WEIGHT = 3.0


def paper_quad_params(mass_kg: float = 1.5) -> dict[str, Any]:
    """rotorpy `quad_params` of the paper's drone class at `mass_kg` (see the module text)."""
    scale = (mass_kg / _HB_MASS_KG) ** (1.0 / 3.0)  # L
    arm_m = _HB_ARM_M * scale
    radius_m = _HB_ROTOR_RADIUS_M * scale
    k_eta = _HB_K_ETA * scale**4
    thrust_n = mass_kg * GRAVITY_MPS2 / 4.0
    omega_hover = np.sqrt(thrust_n / k_eta)
    disc_m2 = np.pi * radius_m**2
    ideal_w = thrust_n**1.5 / np.sqrt(2.0 * AIR_DENSITY_KGM3 * disc_m2)
    k_m = ideal_w / FIGURE_OF_MERIT / omega_hover**3
    k_d = ROTOR_DRAG_PER_MASS * mass_kg / (4.0 * omega_hover)
    diagonal = np.sqrt(0.5)
    ixx, iyy, izz = (i * scale**5 for i in _HB_INERTIA_KGM2)
    c_dx, c_dy, c_dz = (c * scale**2 for c in _HB_FRAME_DRAG)
    return {
        "mass": mass_kg, "Ixx": ixx, "Iyy": iyy, "Izz": izz, "Ixy": 0.0, "Iyz": 0.0, "Ixz": 0.0,
        "num_rotors": 4, "rotor_radius": radius_m,
        "rotor_pos": {f"r{i + 1}": arm_m * np.array([sx * diagonal, sy * diagonal, 0.0])
                      for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1)))},
        "rotor_directions": np.array([1, -1, 1, -1]), "rI": np.zeros(3),
        "c_Dx": c_dx, "c_Dy": c_dy, "c_Dz": c_dz,
        "k_eta": k_eta, "k_m": k_m, "k_d": k_d, "k_z": 0.0, "k_h": 0.0, "k_flap": 0.0,
        "tau_m": 0.02, "rotor_speed_min": 0.0,
        "rotor_speed_max": float(omega_hover * np.sqrt(THRUST_TO_WEIGHT)),
        "motor_noise_std": 0.0,
        "k_w": 1.0, "k_v": 10.0,
        "kp_att": _HB_ATTITUDE_GAINS[0], "kd_att": _HB_ATTITUDE_GAINS[1],
    }


def hover_rotor_speed(params: dict[str, Any]) -> float:
    """Rotor speed (rad/s) at which four rotors carry the weight: √(m g / 4 k_eta)."""
    return float(np.sqrt(params["mass"] * GRAVITY_MPS2 / (params["num_rotors"] * params["k_eta"])))


def electrical_power_w(params: dict[str, Any], rotor_speeds: np.ndarray,
                       efficiency: float = MOTOR_EFFICIENCY) -> np.ndarray:
    """Electrical power (W) from rotor speeds (..., n_rotors) rad/s: Σ k_m·ω³ / efficiency."""
    omega = np.asarray(rotor_speeds, float)
    return params["k_m"] * np.sum(omega**3, axis=-1) / efficiency


def hover_power_w(params: dict[str, Any], efficiency: float = MOTOR_EFFICIENCY) -> float:
    """Electrical power (W) of a steady hover."""
    omega = np.full(params["num_rotors"], hover_rotor_speed(params))
    return float(electrical_power_w(params, omega, efficiency))
