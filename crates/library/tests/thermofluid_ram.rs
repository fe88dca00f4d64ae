//! Ram-air inlet: total temperature and pressure from the US76 atmosphere and Mach number, and
//! the gas sensors, check valve and duct downstream.

mod tf_common;

use tf_common::{last, run};

#[test]
fn ram_air_inlet_delivers_total_conditions() {
    let r = run("models/tests/tf_ram_air.ron");
    // US76 at 11 000 m geopotential (physics reference table A).
    let (t, p, m) = (216.65, 22632.06, 0.8);
    let f: f64 = 1.0 + 0.2 * m * m;
    let (tt, pt) = (t * f, p * f.powf(3.5));
    let (t_amb, p_amb) = (last(&r, "ram.T_amb"), last(&r, "ram.p_t"));
    eprintln!(
        "ram: T_amb {t_amb:.4} K, p_amb {:.2} Pa; T_t {:.4} K (exact {tt:.4}), p_t {p_amb:.2} Pa (exact {pt:.2}); \
         sensed T {:.4} K, p {:.2} Pa, flow {:.6} kg/s",
        last(&r, "ram.p_amb"),
        last(&r, "ram.T_t"),
        last(&r, "Ts.y.u"),
        last(&r, "ps.y.u"),
        last(&r, "ms.y.u"),
    );
    assert!((t_amb - t).abs() < 1e-3);
    assert!((last(&r, "ram.p_amb") - p).abs() < 0.01);
    assert!((last(&r, "ram.T_t") - tt).abs() < 1e-3);
    assert!((last(&r, "ram.p_t") - pt).abs() < 0.05);
    // Adiabatic throttling keeps the total temperature; the sensor sees it downstream.
    assert!((last(&r, "Ts.y.u") - tt).abs() < 1e-6);
    // The duct carries the flow the sensor reports: m = A*sqrt(2*rho/zeta*dp).
    let flow = last(&r, "ms.y.u");
    let p_mid = last(&r, "ps.y.u");
    assert!(flow > 0.0 && p_mid < pt && p_mid > 15000.0);
    // The duct takes rho at the mean pressure and the mean of the two inStream temperatures
    // (the sink offers 250 K for reverse flow).
    let rho = (p_mid + 15000.0) / (2.0 * 287.05 * (tt + 250.0) / 2.0);
    let m_duct = 1e-3 * (2.0 * rho / 2.0 * (p_mid - 15000.0)).sqrt();
    assert!(
        (flow - m_duct).abs() < 1e-3 * m_duct,
        "duct flow {flow} vs {m_duct}"
    );
}
