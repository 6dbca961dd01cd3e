//! DC motor with current PI control and feed-forward (Eq. 4.24, 4.25, Fig. 4.11).

/// Maxon DCX32L-like parameters. K_t is the thesis's (Sec. 4.4.1); R, L and the supply are
/// data-sheet-order values (the thesis gives none); K_e = K_t in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct DcMotorConfig {
    /// Torque constant K_t [N·m/A] (Eq. 4.24; 0.0585).
    pub kt: f64,
    /// Back-emf constant K_e [V·s/rad] (Eq. 4.25).
    pub ke: f64,
    /// Terminal resistance R [Ω].
    pub resistance: f64,
    /// Terminal inductance L [H].
    pub inductance: f64,
    /// Supply voltage of the power stage [V]: |U| ≤ U_supply.
    pub supply: f64,
    /// Torque limit M_dmax [N·m] (Table 4.1: 0.1): the reference is clamped to ±M_dmax.
    pub m_max: f64,
    /// Current-loop crossover ω_c [rad/s]: Kp = L ω_c, Ki = R ω_c (pole-zero cancellation).
    pub bandwidth: f64,
    /// Current-loop period (substep of the physics step) [s].
    pub period: f64,
}

impl DcMotorConfig {
    pub fn dcx32l() -> Self {
        DcMotorConfig {
            kt: 0.0585,
            ke: 0.0585,
            resistance: 1.0,
            inductance: 2.0e-4,
            supply: 24.0,
            m_max: fours_model::thesis::table_4_1::M_DMAX,
            bandwidth: 2.0 * std::f64::consts::PI * 300.0,
            period: 1.0e-4,
        }
    }
}

/// State of the motor and its current controller.
#[derive(Clone, Debug, Default)]
pub struct DcMotor {
    /// Armature current i_m [A].
    pub current: f64,
    /// Integral state of the PI controller [V].
    pub integral: f64,
    /// Last terminal voltage U [V].
    pub voltage: f64,
}

impl DcMotor {
    /// Advances the motor by `dt` at plate speed ω1 [rad/s] toward the torque reference
    /// `m_ref(t)`, in current-loop periods; returns the mean torque K_t ī_m over `dt` [N·m].
    ///
    /// Controller (Fig. 4.11): i_ref = clamp(M_ref, ±M_dmax) / K_t (Motor Model 1), U = R i_ref
    /// (Motor Model 2, feed-forward) + Kp e + ∫ Ki e, clamped to the supply (the integrator
    /// stops while the voltage saturates). Plant (Eq. 4.25): L di/dt + R i + K_e ω1 = U,
    /// integrated exactly over each period with U held.
    pub fn advance(
        &mut self,
        cfg: &DcMotorConfig,
        t0: f64,
        dt: f64,
        omega1: f64,
        m_ref: impl Fn(f64) -> f64,
    ) -> f64 {
        let n = (dt / cfg.period).ceil().max(1.0) as usize;
        let h = dt / n as f64;
        let (kp, ki) = (
            cfg.inductance * cfg.bandwidth,
            cfg.resistance * cfg.bandwidth,
        );
        let decay = (-h * cfg.resistance / cfg.inductance).exp();
        let mut sum_i = 0.0;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            let i_ref = m_ref(t).clamp(-cfg.m_max, cfg.m_max) / cfg.kt;
            let e = i_ref - self.current;
            let u_free = cfg.resistance * i_ref + kp * e + self.integral;
            let u = u_free.clamp(-cfg.supply, cfg.supply);
            if u == u_free {
                self.integral += ki * e * h;
            }
            self.voltage = u;
            // Exact solution of Eq. 4.25 with U and ω1 held over h; the mean current over h
            // enters the torque.
            let i_inf = (u - cfg.ke * omega1) / cfg.resistance;
            let i0 = self.current;
            self.current = i_inf + (i0 - i_inf) * decay;
            let tau = cfg.inductance / cfg.resistance;
            sum_i += i_inf + (i0 - i_inf) * tau / h * (1.0 - decay);
        }
        cfg.kt * sum_i / n as f64
    }
}
