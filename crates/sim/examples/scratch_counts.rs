fn main() {
    for f in std::env::args().skip(1) {
        let m = match t2t::load(std::path::Path::new(&f)) {
            Ok(m) => m,
            Err(e) => {
                println!("{f}: {e}");
                continue;
            }
        };
        match t2t::compile(&m, &Default::default()) {
            Ok(c) => {
                let s = c.summary();
                println!("{f}: {:?}\n  cols {:?}", s, c.model().names);
                let mut opts = t2t::SimOptions::from_experiment(&c.experiment());
                if let Ok(r) = std::env::var("RTOL") {
                    opts.rtol = r.parse().unwrap();
                    opts.atol = opts.rtol * 1e-2;
                }
                if std::env::var("REPORT").is_ok() {
                    println!("{}", c.structure_report());
                }
                let out = t2t::simulate(&c, &opts, &mut |_| true);
                println!(
                    "  sim: err={:?} steps={} rows={}",
                    out.error,
                    out.stats.steps,
                    out.results.time.len()
                );
            }
            Err(e) => println!("{f}: {e}"),
        }
    }
}
