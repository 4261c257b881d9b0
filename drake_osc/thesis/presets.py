"""The numbers of Xia (2007), in one place: controller gains, adaptation gains,
the identified friction, the tables the experiments compare against, and
presets: the thesis' settings as the library's configurations (the library's
classes take their gains explicitly; these give the thesis').

Every other module imports them from here; none copies them (the identified
friction is the robot's data, station.puma560, named here as the thesis
names it). Diagonal task gains are 6-vectors [x y z φx φy φz] in 1/s, as the
thesis writes them. Where the thesis gives no value, the constant says
ASSUMED and why.
"""

from drake_osc.math.friction import DEFAULT_DECAY
from drake_osc.math.trajectories import ForceProfile
from drake_osc.station.puma560 import (IDENTIFIED_COULOMB, IDENTIFIED_STATIC,
                                       IDENTIFIED_VISCOUS)

# ---------------------------------------------------------------------------
# Chapters 3-4: observer-controller, robust observer-controller, backward
# difference.
# ---------------------------------------------------------------------------

# (3.62): the observer-controller's gains.
OC_K_ND = (220.0, 220.0, 220.0, 66.0, 66.0, 66.0)
OC_K = (200.0, 200.0, 200.0, 60.0, 60.0, 60.0)
OC_K_S = (180.0, 180.0, 180.0, 54.0, 54.0, 54.0)
# (4.34): the robust terms k_i.
ROC_K_I = (2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0)
# (3.63)/(4.35): the backward-difference controller's gains.
BD_K_ND = (20.0, 20.0, 20.0, 12.0, 12.0, 12.0)
BD_K_S = (90.0, 90.0, 90.0, 30.0, 30.0, 30.0)
# Sec. 3.5.2: the backward difference's 2nd-order Butterworth low-pass [Hz].
BD_CUTOFF_HZ = 100.0

# ---------------------------------------------------------------------------
# Chapters 5-7: adaptive friction compensation.
# ---------------------------------------------------------------------------

# (5.55) = (7.45): the adaptive observer-controller's gains.
ADAPTIVE_K_ND = (120.0, 120.0, 120.0, 35.0, 35.0, 35.0)
ADAPTIVE_K = (108.0, 108.0, 108.0, 32.0, 32.0, 32.0)
ADAPTIVE_K_S = (97.0, 97.0, 97.0, 30.0, 30.0, 30.0)
ADAPTIVE_K_I = (2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0)
# Sec. 5.5: "All the diagonal terms of the 18x18 friction adaptation gains
# K_ad were selected to be 500"; Sec. 7.5: "... to be 100".
THESIS_K_AD = {"observed": 500.0, "desired": 100.0}
# Chapter 6 gives no K_ad (Sec. 6.4 gives k = 50 and K_f (6.19) only):
# ASSUMED, the ch. 7 value.
FILTERED_K_AD = 100.0
# Sec. 6.4: the scalar gain k of kΛr in (6.9) [1/s], and K_f (6.19) [1/s].
FILTERED_K = 50.0
THESIS_K_F = (32.0, 37.0, 43.0, 53.0, 77.0, 50.0)
# Ch. 6 does not repeat the backward difference's cutoff: ASSUMED ch. 3-4's.
FILTERED_CUTOFF_HZ = BD_CUTOFF_HZ
# tau_dec of (2.5) [s^2/rad^2], known (Sec. 5.2.2): 1 in Secs. 5.5, 6.4.2, 7.5.
THESIS_DECAY = DEFAULT_DECAY
# Table 5.2: the thesis' identified joint friction, joints 1-6: the PUMA's
# data, kept with the robot (station.puma560).
THESIS_VISCOUS = IDENTIFIED_VISCOUS  # N m s/rad
THESIS_COULOMB = IDENTIFIED_COULOMB  # N m
THESIS_STATIC = IDENTIFIED_STATIC  # N m (tau_sti)

# ---------------------------------------------------------------------------
# Chapters 8-9: parallel force/motion control.
# ---------------------------------------------------------------------------

# (8.45): the observer-controller's gains; (8.52): the backward-difference
# ("filtered velocity") controller's.
CH8_OC_K_ND = ADAPTIVE_K_ND
CH8_OC_K = ADAPTIVE_K
CH8_OC_K_S = ADAPTIVE_K_S
CH8_OC_K_I = ADAPTIVE_K_I
CH8_BD_K_ND = BD_K_ND
CH8_BD_K_S = BD_K_S
CH8_BD_K_I = (100.0, 100.0, 100.0, 120.0, 120.0, 120.0)
# Sec. 8.4: f_d [N] in W (pressing down with 10 N), Σ_F, Σ_M (8.43)-(8.44).
CH8_DESIRED_FORCE_N = (0.0, 0.0, -10.0)
CH8_SIGMA_F = (1.0, 1.0, 0.1)
CH8_SIGMA_M = (1.0, 1.0, 1.0)

# ---------------------------------------------------------------------------
# The thesis' tables (what the experiments compare against).
# ---------------------------------------------------------------------------

# Tables 3.1, 3.2, 4.1, 4.2: max |e| per axis [mm, mm, mm, deg, deg, deg] of
# the observer-controller (OC, ch. 3), the robust one (ROC, ch. 4) and the
# backward-difference controller (BD), per table and row.
THESIS_TRACKING = {
    "3.1": {"OC": [0.68, 0.53, 0.49, 0.08, 0.04, 0.09],
            "BD": [1.02, 0.75, 1.55, 0.20, 0.14, 0.22]},
    "3.2": {"OC": [0.74, 0.53, 0.71, 0.08, 0.04, 0.09],
            "BD": [1.96, 1.40, 3.12, 0.30, 0.38, 0.33]},
    "4.1": {"ROC": [0.57, 0.44, 0.40, 0.04, 0.03, 0.06],
            "BD": [1.02, 0.75, 1.55, 0.20, 0.14, 0.22]},
    "4.2": {"ROC": [0.70, 0.48, 0.67, 0.03, 0.03, 0.07],
            "BD": [1.96, 1.58, 3.12, 0.30, 0.38, 0.33]},
}

# Tables 5.1, 5.3, 6.1, 6.2, 7.1, 7.3: max |e| per axis [mm, mm, mm, deg, deg,
# deg] with and without friction compensation.
THESIS_FRICTION_TRACKING = {
    "5.1": [0.37, 0.44, 0.27, 0.06, 0.04, 0.06],   # ch. 5, with compensation
    "5.3": [1.84, 1.58, 1.30, 0.11, 0.09, 0.19],   # ch. 5, without
    "6.1": [1.88, 1.73, 1.90, 0.18, 0.18, 0.19],   # ch. 6, without
    "6.2": [0.65, 0.47, 0.40, 0.09, 0.04, 0.07],   # ch. 6, with
    "7.1": [0.45, 0.62, 0.37, 0.04, 0.04, 0.11],   # ch. 7, with
    "7.3": [2.14, 1.59, 1.51, 0.08, 0.07, 0.14],   # ch. 7, without
}
# Secs. 5.5.1, 6.4.2, 7.5.1: "with compensation the max errors are lo-hi
# times smaller" (lo, hi), per section.
THESIS_COMPENSATION_RATIO = {
    "5.5.1": (2.0, 5.0),
    "6.4.2": (3.0, 5.0),
    "7.5.1": (1.3, 4.7),
}
# Tables 5.2, 6.3, 7.2: the identified friction coefficients per joint,
# tau_vis [N m s/rad], tau_cou, tau_sti [N m]. Table 5.2 is THESIS_VISCOUS,
# THESIS_COULOMB, THESIS_STATIC (the simulated robot's truth preset "thesis").
THESIS_IDENTIFIED = {
    "5.2": {"viscous": list(THESIS_VISCOUS),
            "coulomb": list(THESIS_COULOMB),
            "static": list(THESIS_STATIC)},
    "6.3": {"viscous": [0.2, 0.4, 0.6, 0.01, 0.01, 0.01],
            "coulomb": [4.0, 5.3, 3.0, 0.8, 0.4, 0.5],
            "static": [4.0, 5.0, 2.0, 0.8, 0.5, 0.6]},
    "7.2": {"viscous": [0.2, 0.5, 1.3, 0.3, 0.1, 0.1],
            "coulomb": [3.5, 4.8, 2.3, 0.8, 0.2, 0.5],
            "static": [3.5, 4.7, 2.0, 0.7, 0.2, 0.5]},
}

# Chapters 8-9, contact with a hard surface, per table (Fig. 8.3 states a
# claim instead): the figures and tables it is read from, the contact force
# held around (mean) and its range (max, min) [N], and the max tracking errors
# at impact [mm, mm, deg, deg, deg].
THESIS_CONTACT = {
    "Table 8.1": {"table": "Fig. 8.1 / Table 8.1", "mean": -8.6,
                  "range": [5.0, -56.0],
                  "impact_errors": [4.69, 3.09, 0.20, 0.97, 0.48]},
    "Fig. 8.3": {"table": "Fig. 8.3", "claim": "unstable"},
    "Table 8.2": {"table": "Figs. 8.4, 8.5 / Table 8.2", "mean": -8.2,
                  "range": [16.0, -69.0],
                  "impact_errors": [8.68, 5.20, 0.80, 4.33, 1.98]},
    "Table 9.1": {"table": "Figs. 9.1, 9.2 / Table 9.1", "mean": -9.5,
                  "range": [-3.0, -40.0],
                  "impact_errors": [2.55, 1.22, 0.07, 0.38, 0.13]},
}

# The scenarios (diagrams/NAME.yaml) that reproduce the rows of Tables
# 3.1-4.2: table -> {row label: scenario}.
TRACKING_TABLES = {
    "3.1": {"OC": "ch3_oc", "BD": "ch3_bd"},
    "3.2": {"OC": "ch3_oc_payload", "BD": "ch3_bd_payload"},
    "4.1": {"ROC": "ch4_roc", "BD": "ch4_bd"},
    "4.2": {"ROC": "ch4_roc_payload", "BD": "ch4_bd_payload"},
}


# ---------------------------------------------------------------------------
# Presets: the thesis' settings as library configurations (the library's
# classes take their gains explicitly). Each call returns new objects.
# ---------------------------------------------------------------------------

def oc_gains():
    """An ObserverController's fields for the ch. 3-4 observer-controller:
    (3.62) and the 100 Hz filter of the backward-difference twin."""
    return dict(k_nd=list(OC_K_ND), k_s=list(OC_K_S), k=list(OC_K),
                filter_cutoff_hz=BD_CUTOFF_HZ)


def bd_gains():
    """An ObserverController's fields for the ch. 3-4 backward-difference
    controller: (3.63) and the 100 Hz Butterworth (3.64)."""
    return dict(velocity_source="backward_difference", k_nd=list(BD_K_ND),
                k_s=list(BD_K_S), filter_cutoff_hz=BD_CUTOFF_HZ)


def ch8_gains():
    """A ForceMotionController's fields for the ch. 8 task with the observer:
    gains (8.45), f_d and Σ_F, Σ_M of Sec. 8.4, and the 100 Hz filter."""
    return dict(k_nd=list(CH8_OC_K_ND), k_s=list(CH8_OC_K_S), k=list(CH8_OC_K),
                k_i=list(CH8_OC_K_I), filter_cutoff_hz=BD_CUTOFF_HZ,
                desired_force_P=ForceProfile(
                    times_s=[0.0], values_N=[list(CH8_DESIRED_FORCE_N)]),
                sigma_F=list(CH8_SIGMA_F), sigma_M=list(CH8_SIGMA_M))


def adaptive_gains():
    """An AdaptiveObserverController's gains (5.55) = (7.45)."""
    return dict(k_nd=list(ADAPTIVE_K_ND), k_s=list(ADAPTIVE_K_S),
                k=list(ADAPTIVE_K), k_i=list(ADAPTIVE_K_I))


def thesis_adaptation_config(law):
    """The FrictionAdaptationConfig of the thesis' `law`: K_ad = 500 (Sec.
    5.5) / 100 (Sec. 7.5), tau_dec = 1, theta_hat(0) = 0; "filtered": K_f of
    (6.19) and the ASSUMED K_ad = FILTERED_K_AD (ch. 6 states none). Freeze
    and clipping at their defaults (the thesis uses neither in its
    experiments)."""
    from drake_osc.systems.friction_adapter import (LAWS,
                                                    FrictionAdaptationConfig)

    if law not in LAWS:
        raise ValueError(f"law = {law!r} is not allowed; use one of "
                         f"{', '.join(repr(x) for x in LAWS)}")
    if law == "filtered":
        return FrictionAdaptationConfig(law=law, K_ad=[FILTERED_K_AD],
                                        K_f=list(THESIS_K_F))
    return FrictionAdaptationConfig(law=law, K_ad=[THESIS_K_AD[law]])


def thesis_adaptive_observer_controller(law, *, enabled=True):
    """The thesis' ch. 5 (law "observed") or ch. 7 (law "desired") controller:
    gains (5.55) = (7.45), thesis_adaptation_config(law); enabled=False for the
    no-compensation twin."""
    from drake_osc.run.adaptive import AdaptiveObserverController

    friction = thesis_adaptation_config(law)
    friction.enabled = enabled
    config = AdaptiveObserverController(**adaptive_gains(), friction=friction)
    config.validate()
    return config


def thesis_filtered_adaptive_controller(*, enabled=True):
    """The thesis' ch. 6 controller (Sec. 6.4: k = 50, K_f (6.19), 100 Hz,
    K_ad = FILTERED_K_AD assumed); enabled=False for the no-compensation twin."""
    from drake_osc.run.adaptive import FilteredAdaptiveController

    friction = thesis_adaptation_config("filtered")
    friction.enabled = enabled
    config = FilteredAdaptiveController(
        k=FILTERED_K, K_f=list(THESIS_K_F), filter_cutoff_hz=FILTERED_CUTOFF_HZ,
        friction=friction)
    config.validate()
    return config


def observer_controller(**fields):
    """An ObserverController with the ch. 3 gains (oc_gains) and `fields`
    over them (e.g. **bd_gains() for the backward-difference controller)."""
    from drake_osc.run.observer_based import ObserverController

    return ObserverController(**{**oc_gains(), **fields})


def force_motion_controller(**fields):
    """A ForceMotionController with the ch. 8 task's settings (ch8_gains) and
    `fields` over them."""
    from drake_osc.run.force_motion import ForceMotionController

    return ForceMotionController(**{**ch8_gains(), **fields})


def adaptation_config(law="observed", **fields):
    """thesis_adaptation_config(law) with `fields` over it (an unknown law is
    kept, for validate() to refuse by name)."""
    import dataclasses

    from drake_osc.systems.friction_adapter import LAWS

    base = thesis_adaptation_config(law if law in LAWS else "observed")
    return dataclasses.replace(base, law=law, **fields)


# ---------------------------------------------------------------------------
# The thesis' maxima beside a run's tracking-error figure.
# ---------------------------------------------------------------------------

def _same_task(scenario, named):
    """True when `scenario` is the named scenario file up to run length,
    measurement window and logging (what the thesis' numbers were taken for)."""
    return (scenario.station == named.station
            and scenario.trajectory == named.trajectory
            and scenario.controller == named.controller)


def tracking_maxima(scenario, name):
    """The thesis' max |e| (mm ×3, ° ×3) and its table's name when `scenario`
    is exactly one of the scenarios of TRACKING_TABLES, else None: the lookup
    register_tracking_maxima gives viz.plotting."""
    from drake_osc.run.scenario import load_scenario, scenario_names

    for table, rows in TRACKING_TABLES.items():
        for row, scenario_name in rows.items():
            if (scenario_name == name and scenario is not None
                    and name in scenario_names()
                    and _same_task(scenario, load_scenario(name))):
                return list(THESIS_TRACKING[table][row]), f"Table {table}, {row}"
    return None


def register_tracking_maxima():
    """Makes viz.plotting draw the thesis' maxima (tracking_maxima) on the
    tracking-error figure of the thesis' own scenarios."""
    from drake_osc.viz import plotting

    plotting.register_published_maxima(tracking_maxima)
