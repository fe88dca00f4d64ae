//! `t2t-bench flat`: the flat model of a generated benchmark model or a RON file, as text.
//!
//! A change to instantiation (netlist to flat model) that is meant to be a pure speed-up must
//! leave the flat model byte-identical: the same symbols with the same roles and attributes, the
//! same equations with the same expression node ids (so the same hash-consing order), the same
//! ports and connection sets. Dump before and after and compare with `cmp`:
//!
//! ```text
//! t2t-bench flat gas_chain:50 thermal_grid:100 models/examples/*.ron > before.txt
//! ```
//!
//! `--time` instead times instantiation alone (wall and CPU time, peak memory) for each
//! argument.

use std::fmt::Write as _;
use std::time::Instant;

use crate::compile::{cpu_s, generate, peak_mib};

/// Options of the `flat` subcommand.
#[derive(clap::Args, Debug)]
pub struct FlatArgs {
    /// Models: `<generated model>:<N>` (e.g. `gas_chain:50`) or paths of RON files.
    #[arg(required = true)]
    pub models: Vec<String>,
    /// Time instantiation instead of dumping the flat model.
    #[arg(long)]
    pub time: bool,
}

/// Runs the `flat` subcommand.
///
/// # Errors
/// An unknown generated model or a size that is not a number.
pub fn run(args: &FlatArgs) -> Result<(), String> {
    let reg = t2t_library::standard_registry();
    for a in &args.models {
        let (net, diags) = match a.split_once(':') {
            Some((model, n)) if !a.ends_with(".ron") => {
                let n: usize = n
                    .parse()
                    .map_err(|_| format!("`{a}`: size must be a number"))?;
                let text = generate(model, n)?;
                t2t_netlist::load_str(&format!("{model}.ron"), &text)
            }
            _ => t2t_netlist::load(a),
        };
        let Some(net) = net else {
            println!("=== {a}: load failed ({} diagnostics)", diags.len());
            continue;
        };
        if args.time {
            let (c0, t0) = (cpu_s(), Instant::now());
            let (flat, _, _, _) = t2t_compile::instantiate(&net, &reg, &[]);
            let wall = t0.elapsed().as_secs_f64();
            let cpu = cpu_s() - c0;
            match flat {
                Some(m) => println!(
                    "FLAT {a} instantiate_wall_s={wall:.3} instantiate_cpu_s={cpu:.3} nodes={} \
                     symbols={} equations={} peak_mib={:.0}",
                    m.arena.len(),
                    m.syms.len(),
                    m.equations.len(),
                    peak_mib()
                ),
                None => println!("FLAT {a} instantiate failed"),
            }
        } else {
            print!("{}", dump(a, &net, &reg));
        }
    }
    Ok(())
}

/// The flat model of `net` (and the compile errors, if any) as text.
fn dump(name: &str, net: &t2t_netlist::Netlist, reg: &t2t_domain::Registry) -> String {
    let mut out = String::new();
    let (flat, diags, index, info) = t2t_compile::instantiate(net, reg, &[]);
    let _ = writeln!(out, "=== {name}");
    for d in &diags {
        let _ = writeln!(out, "diag {}", d.render(&net.sources));
    }
    let _ = writeln!(out, "info {info:?}");
    let Some(m) = flat else {
        return out;
    };
    let _ = writeln!(out, "arena {}", m.arena.len());
    for (i, s) in m.syms.iter().enumerate() {
        let _ = writeln!(
            out,
            "sym {i} {} {:?} {:?} {:?}",
            m.names.get(i).unwrap_or(""),
            s.role,
            s.attrs,
            s.der
        );
    }
    let show = |e| m.arena.display(e, &|s| m.name_of(s));
    for (tag, eqs) in [("eq", &m.equations), ("ieq", &m.initial_equations)] {
        for e in eqs {
            let (r, o) = (e.residual, &e.origin);
            let _ = writeln!(out, "{tag} {r:?} {o:?} | {}", show(r));
        }
    }
    for c in &m.connection_aliases {
        let _ = writeln!(out, "calias {c:?} | {}", m.connection_text(c.text));
    }
    for p in &m.ports {
        let _ = writeln!(out, "port {p:?}");
    }
    for p in &m.instances {
        let _ = writeln!(out, "inst {p:?}");
    }
    for c in m.connections.iter() {
        let c: Vec<&str> = c
            .iter()
            .map(|&p| m.ports[p as usize].path.as_str())
            .collect();
        let _ = writeln!(out, "conn {c:?}");
    }
    match t2t_compile::compile_flat(m) {
        Ok(c) => {
            let _ = writeln!(out, "compiled {} {}", c.size(), c.row_idx.len());
        }
        Err(es) => {
            for e in es {
                let _ = writeln!(out, "cerr {}", index.diagnostic(&e).render(&net.sources));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Instantiation is deterministic (no hash-map order leaks into node or symbol order), which
    /// is what makes comparing dumps of two builds meaningful.
    #[test]
    fn dumps_of_the_same_model_are_identical_and_complete() {
        let reg = t2t_library::standard_registry();
        for (model, n) in [("gas_chain", 3), ("thermal_grid", 9)] {
            let text = generate(model, n).unwrap();
            let dumps: Vec<String> = (0..2)
                .map(|_| {
                    let (net, _) = t2t_netlist::load_str("m.ron", &text);
                    dump(model, &net.unwrap(), &reg)
                })
                .collect();
            assert_eq!(dumps[0], dumps[1], "{model}");
            assert!(dumps[0].contains("\ncompiled "), "{model}: {}", dumps[0]);
            assert!(dumps[0].lines().filter(|l| l.starts_with("eq ")).count() > n);
            assert!(
                dumps[0]
                    .lines()
                    .filter(|l| l.starts_with("calias "))
                    .count()
                    > n
            );
        }
    }
}
