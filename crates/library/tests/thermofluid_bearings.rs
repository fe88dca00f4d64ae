//! Four bearing nodes designed for given oil temperature rises reproduce them at the design
//! point (paper Eqs. 29-30).

mod tf_common;

use tf_common::{last, run, t_of_h};

#[test]
fn four_bearing_nodes_reproduce_the_design_rise() {
    let r = run("models/tests/tf_bearings.ron");
    let oil = t2t_media::medium("Oil-23699").unwrap();
    let l = oil.as_liquid().unwrap();
    let (t_in, m) = (340.0, 0.1);
    let mut h_mix = 0.0;
    for (name, t_node, t_out) in [
        ("fan", 400.0, 345.0),
        ("comp", 600.0, 350.0),
        ("lpt", 800.0, 360.0),
        ("hpt", 1000.0, 370.0),
    ] {
        let t = last(&r, &format!("{name}.T"));
        let q = last(&r, &format!("{name}.Q"));
        let flow = last(&r, &format!("{name}.a.m_flow"));
        // Eq. 30 with the mean cp of the rise.
        let rt = (t_node - t_out) / (m * (l.h(t_out).unwrap() - l.h(t_in).unwrap()));
        eprintln!(
            "bearing {name}: T_out {t:.6} K (design {t_out}), rise {:.6} K, Q {q:.2} W, R_T {:.6e} K/W, flow {flow:.9}",
            t - t_in,
            last(&r, &format!("{name}.R_T"))
        );
        assert!(
            ((t - t_in) - (t_out - t_in)).abs() < 1e-6 * (t_out - t_in),
            "{name}: rise {t}"
        );
        assert!((last(&r, &format!("{name}.R_T")) - rt).abs() < 1e-12 * rt);
        assert!((q - (t_node - t) / rt).abs() < 1e-6 * q);
        assert!((flow - m).abs() < 1e-9, "{name}: design flow {flow}");
        h_mix += l.h(t_out).unwrap() / 4.0;
    }
    // The mixed oil leaving the four nodes (equal flows: enthalpy average), as the outlet
    // junction delivers it to the sink.
    let t_mix = t_of_h(l, h_mix);
    let t_j3 = t_of_h(l, last(&r, "j3.c.h_outflow"));
    eprintln!("bearings: mixed outlet {t_j3:.6} K, expected {t_mix:.6} K");
    assert!((t_j3 - t_mix).abs() < 1e-6);
}
