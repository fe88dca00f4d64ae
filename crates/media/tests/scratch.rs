use t2t_media::*;
use t2t_media::ad::*;
use t2t_expr::max_partial_error;
#[test]
fn scratch() {
    let air = Gas::air();
    for t in [200.0, 300.0, 400.0, 1000.0, 1500.0, 2000.0] {
        println!("T {t} cp {} gamma {} R {}", air.cp(t,0.0).unwrap(), air.gamma(t,0.0).unwrap(), air.r(0.0));
    }
    let s = atmos::atmosphere_geopotential(11000.0, 0.0).unwrap();
    println!("{s:?}");
    println!("{:?}", atmos::atmosphere_geopotential(20000.0, 0.0).unwrap());
    println!("{:?}", atmos::atmosphere_geometric(11000.0, 0.0).unwrap());
    println!("{:?}", atmos::atmosphere_geometric(86000.0, 0.0).unwrap());
    let g = flow::OrificeGas { gamma: 1.4, r: 287.05, dp_reg_rel: 0.005 };
    for pb in [100e3, 264.141e3, 300e3, 400e3, 450e3, 490e3, 499e3, 500e3, 501e3] {
        println!("pb {pb} mdot {}", flow::orifice_mdot(500e3, pb, 400.0, 400.0, 1e-4, 1.0, &g));
    }
    println!("Nu {}", heat::gnielinski(1e5, 1.2, 0.0185));
    println!("comp {}", turbo::compressor_t_out_const_gamma(288.15, 10.0, 0.85, 1.4));
    println!("turb {}", turbo::turbine_t_out_const_gamma(1500.0, 0.25, 0.9, 1.4));
    println!("comp NASA {}", turbo::compressor_t_out(&air, 288.15, 10.0, 0.85, 0.0).unwrap());
    let cg = Gas::combustion(12.0, 23.0);
    println!("far_st {}", cg.far_stoich());
    let f = cg.function(GasProp::TFromS);
    let s = cg.s(1200.0, 5e5, 0.02).unwrap();
    let args = [s, 5e5, 0.02];
    println!("T {} err {}", f.eval(&args), max_partial_error(&*f, &args, 1e-12));
    let d = f.partial(0).unwrap();
    println!("err2 {}", max_partial_error(&*d, &args, 1e-12));
    let f = turbo::machine_t_out_function(&cg, false);
    let args = [1500.0, 0.25, 0.9, 0.02];
    println!("T {} err {}", f.eval(&args), max_partial_error(&*f, &args, 1e-12));
    let d = f.partial(3).unwrap();
    println!("err2 {} {}", max_partial_error(&*d, &args, 1e-12), d.partial(0).unwrap().partial(1).unwrap().eval(&args));
    let f = flow::orifice_function(g);
    for pb in [100e3, 300e3, 499e3, 499.5e3,500.5e3, 510e3] {
    let args = [500e3, pb, 400.0, 350.0, 1e-4, 0.8];
    println!("pb {pb} m {} err {}", f.eval(&args), max_partial_error(&*f, &args, 1e-12));
    }
}
