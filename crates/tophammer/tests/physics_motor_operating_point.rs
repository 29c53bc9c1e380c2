//! The rotation motor's documented default operating point (issue 26; `docs/model/hydraulics.md`,
//! "Parameters": 400 cm^3/rev, "344 N m at the 54 bar MWD median rotation pressure, 200 rpm at
//! 80 L/min"), from eqs. (9)-(10) of the default motor:
//!
//! ```text
//! T_M = Δp V_M,   Q_M = V_M n_M + C_M Δp   (steady: Q_M = Q_A)
//! V_M = 400e-6 m^3/rev / (2 pi) = 6.366e-5 m^3/rad
//! ```
//!
//! The expected values are the documented figures, not the model's constants, so a
//! displacement taken per radian instead of per revolution (2 pi too large) shows.

use tophammer::hydraulics::motor::{MotorParams, RotationMotor};

const BAR: f64 = 1e5;
const LPM: f64 = 1e-3 / 60.0;

#[test]
fn default_motor_gives_344_n_m_at_54_bar_and_200_rpm_at_80_l_per_min() {
    let m = RotationMotor::new(MotorParams::default()).unwrap();
    let dp = 54.0 * BAR;
    // torque: 54 bar x 400 cm^3/rev / (2 pi) = 343.8 N m; the documented 344 N m is rounded
    // to 3 digits, hence 0.1 %
    let r0 = m.rhs(dp, 0.0, 0.0, 0.0, 0.0, 0.0);
    let t_doc = 344.0;
    assert!(
        (r0.torque - t_doc).abs() < 1e-3 * t_doc,
        "motor torque at 54 bar: {:.2} N m, documented {t_doc} N m (tolerance 0.1 %)",
        r0.torque
    );
    // speed: the steady speed that swallows Q_A = 80 L/min at 54 bar (port A's pressure rate
    // zero: Q_M = Q_A). Eq. (9) is linear in the speed, so two evaluations give it exactly.
    let q_a = 80.0 * LPM;
    let q_at = |w: f64| m.rhs(dp, 0.0, w, q_a, 0.0, 0.0).q_motor;
    let slope = q_at(1.0) - q_at(0.0);
    let w = (q_a - q_at(0.0)) / slope;
    let rpm = w * 60.0 / (2.0 * std::f64::consts::PI);
    // 200 rpm without leakage; the documented leakage (2 L/min at 200 bar) takes 0.54 L/min
    // at 54 bar, 0.7 % of the flow: tolerance 1 %
    assert!(
        (rpm - 200.0).abs() < 0.01 * 200.0,
        "motor speed at 80 L/min and 54 bar: {rpm:.2} rpm, documented 200 rpm (tolerance 1 %)"
    );
    let zero = m.rhs(dp, 0.0, w, q_a, 0.0, 0.0).dp_a;
    assert!(
        zero.abs() < 1e-6 * m.params.bulk_modulus_pa,
        "port A pressure rate at the steady speed: {zero:e} Pa/s, expected 0"
    );
}
