//! The named figures a run can end with: what `--metric`, `--target` and a table's columns
//! may name.

/// Every metric a run can report: name and meaning with its unit. Rotational scenes read
/// m as rad and J as the same J.
pub const METRICS: &[(&str, &str)] = &[
    ("x1_max", "max |x1| over the run [m | rad]"),
    ("x1_rms", "RMS of x1 over the samples of the run [m | rad]"),
    (
        "x1_late_peak",
        "max |x1| over the last tenth of the run [m | rad]",
    ),
    ("u1_end", "deformation u1 at the end [m | rad]"),
    ("u2_end", "deformation u2 at the end [m | rad]"),
    ("stored_energy", "energy in both springs at the end [J]"),
    ("kinetic_energy", "kinetic energy at the end [J]"),
    (
        "work_disturbance",
        "work of the disturbance F or M_d over the run [J]",
    ),
    ("work_base", "work of the moving base over the run [J]"),
    (
        "dissipated",
        "viscous, Coulomb and clutch losses over the run [J]",
    ),
    ("switches", "number of state changes"),
    (
        "k_eq",
        "k_eq/k from the dominant line of x1 between 0.2 and 5 ω0, Eq. 2.34/2.35 ([analysis] equivalent_stiffness) [-]",
    ),
    (
        "switch_fraction",
        "fraction of sampling instants with a switch",
    ),
    (
        "x_s_max",
        "x_S,max / x̂0, shock isolation criterion (Eq. 6.9; versine base)",
    ),
    (
        "x_r_max",
        "x_R,max / x̂0, residual vibration criterion (Eq. 6.10; versine base)",
    ),
    (
        "x_r_peak",
        "max |x1| / x̂0 over the window of Eq. 6.10 (versine base)",
    ),
    ("locks", "clutch locks (rig with electromagnetic clutches)"),
    (
        "lock_delay",
        "mean delay from a command to the locked clutch [s] (rig)",
    ),
    ("slips", "clutch slips, Eq. 4.15 violated (rig)"),
    ("overloads", "spring torques above M_kmax, Eq. 4.23 (rig)"),
    ("motor_work", "work of the motor torque M_d [J] (rig)"),
    (
        "energy_residual",
        "energy books' residual / energy put in: initial mechanical energy + |motor work| + |base work| (rig)",
    ),
    (
        "k_lines",
        "stiffness by the regression lines of Eq. 4.31, their mean slope [N/m | N·m/rad] ([analysis] identification)",
    ),
    (
        "coulomb_lines",
        "Coulomb force or torque by the lines of Eq. 4.31, half the gap of their intercepts [N | N·m] ([analysis] identification)",
    ),
    (
        "k_dynamic",
        "stiffness by the dynamic fit F = k x1 + m ẍ1 + d ẋ1 + F_c sgn ẋ1 + b [N/m | N·m/rad] ([analysis] identification)",
    ),
    ("inertia_dynamic", "mass or inertia by the dynamic fit [kg | kg·m²] ([analysis] identification)"),
    (
        "viscous_dynamic",
        "viscous coefficient d by the dynamic fit [N·s/m | N·m·s/rad] ([analysis] identification)",
    ),
    (
        "coulomb_dynamic",
        "Coulomb force or torque by the dynamic fit [N | N·m] ([analysis] identification)",
    ),
    ("fit_x1", "fit of x1 to the [measured] log, 100 (1 - NRMSE), as MATLAB's compare [%]"),
    ("fit_v1", "fit of v1 to the [measured] log [%]"),
    ("fit_x2", "fit of x2 to the [measured] log [%]"),
    ("fit_u1", "fit of u1 to the [measured] log [%]"),
    ("fit_u2", "fit of u2 to the [measured] log [%]"),
    ("nrmse_x1", "NRMSE of x1 against the [measured] log, |y - yhat| / |y - mean y| [-]"),
    ("nrmse_v1", "NRMSE of v1 against the [measured] log [-]"),
    ("nrmse_x2", "NRMSE of x2 against the [measured] log [-]"),
    ("nrmse_u1", "NRMSE of u1 against the [measured] log [-]"),
    ("nrmse_u2", "NRMSE of u2 against the [measured] log [-]"),
];

/// The metric of that name, as the catalogue spells it.
pub fn metric_named(name: &str) -> Option<&'static str> {
    METRICS.iter().find(|(n, _)| *n == name).map(|(n, _)| *n)
}

/// Every metric's name, comma-separated, for an error that names an unknown one.
pub fn metric_names() -> String {
    METRICS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(", ")
}

/// The doc line of a metric, if it exists.
pub fn describe(name: &str) -> Option<&'static str> {
    METRICS.iter().find(|(n, _)| *n == name).map(|(_, d)| *d)
}
