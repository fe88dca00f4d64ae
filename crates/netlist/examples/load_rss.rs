//! Memory of a loaded netlist: generates the benchmark's `gas_chain` text (as
//! `t2t-bench compile` does), loads it, and prints the resident set and minor page faults after
//! loading. `cargo run --release -p t2t-netlist --example load_rss -- 100000`

use std::fmt::Write;

fn gas_chain(n: usize) -> String {
    let mut s = String::with_capacity(n * 160 + 256);
    let _ = writeln!(
        s,
        "Model(\n    doc: \"gas_chain with {n} nodes (t2t-bench)\","
    );
    s.push_str("    components: {\n");
    let mut conns: Vec<String> = Vec::new();
    s.push_str(
        "        \"src\": (type: \"GasBoundaryPT\", params: { \"p\": 2e5, \"T\": 300.0 }),\n",
    );
    s.push_str(
        "        \"sink\": (type: \"GasBoundaryPT\", params: { \"p\": 1e5, \"T\": 300.0 }),\n",
    );
    for i in 0..=n {
        let _ = writeln!(
            s,
            "        \"O{i}\": (type: \"GasOrifice\", params: {{ \"A\": 1e-4, \"Cd\": 0.8 }}),"
        );
        let left = if i == 0 {
            "src.port".to_string()
        } else {
            format!("P{}.outlet", i - 1)
        };
        conns.push(format!("[\"{left}\", \"O{i}.a\"]"));
        if i < n {
            let p = 2e5 - 1e5 * (i as f64 + 0.5) / (n as f64 + 1.0);
            let _ = writeln!(
                s,
                "        \"P{i}\": (type: \"GasPlenum\", params: {{ \"V\": 0.01, \"p_start\": {p:.1}, \"T_start\": 300.0 }}, start: {{ \"p\": {p:.1}, \"T\": 300.0 }}, fixed: [\"p\", \"T\"]),"
            );
            conns.push(format!("[\"O{i}.b\", \"P{i}.inlet\"]"));
        } else {
            conns.push(format!("[\"O{i}.b\", \"sink.port\"]"));
        }
    }
    s.push_str("    },\n    connections: [\n");
    for c in &conns {
        let _ = writeln!(s, "        {c},");
    }
    s.push_str("    ],\n)\n");
    s
}

/// (resident set in KiB, minor faults) of this process.
fn mem() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0);
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let flt = stat
        .rfind(')')
        .and_then(|p| stat[p + 1..].split_whitespace().nth(7)?.parse().ok())
        .unwrap_or(0);
    (rss, flt)
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(100_000);
    let text = gas_chain(n);
    let (rss0, flt0) = mem();
    let t = std::time::Instant::now();
    let (net, diags) = t2t_netlist::load_str("gas_chain.ron", &text);
    let secs = t.elapsed().as_secs_f64();
    let (rss1, flt1) = mem();
    assert!(diags.is_empty() && net.is_some());
    println!(
        "n={n} text_mib={:.1} load_s={secs:.3} rss_before_mib={:.1} rss_after_mib={:.1} \
         rss_growth_mib={:.1} minflt={}",
        text.len() as f64 / 1048576.0,
        rss0 as f64 / 1024.0,
        rss1 as f64 / 1024.0,
        (rss1 - rss0) as f64 / 1024.0,
        flt1 - flt0
    );
    drop(net);
}
