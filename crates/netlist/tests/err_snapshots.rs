//! Every `models/tests/err/netlist_*.ron` renders to the snapshot `netlist_*.snap` beside it.
//! Re-bless with `T2T_BLESS=1 cargo test -p t2t-netlist --test err_snapshots`.

use std::path::{Path, PathBuf};
use t2t_netlist::*;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn err_files() -> Vec<PathBuf> {
    let dir = root().join("models/tests/err");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("models/tests/err exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("netlist_") && n.ends_with(".ron") && p.is_file()
        })
        .collect();
    v.sort();
    v
}

fn render(path: &Path) -> (String, usize) {
    let opts = LoadOptions {
        display_base: Some(root()),
        ..Default::default()
    };
    let (net, diags) = load_with(path, &opts);
    let sources = net.map(|n| n.sources).unwrap_or_default();
    let errors = diags.iter().filter(|d| d.is_error()).count();
    (render_all(&diags, &sources), errors)
}

#[test]
fn err_snapshots() {
    let bless = std::env::var("T2T_BLESS").is_ok_and(|v| v == "1");
    let files = err_files();
    assert!(
        files.len() >= 15,
        "expected the netlist error corpus, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let (out, errors) = render(f);
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        if errors == 0 {
            failures.push(format!("{name}: expected at least one error, got none"));
        }
        let snap = f.with_extension("snap");
        if bless {
            std::fs::write(&snap, &out).unwrap();
            continue;
        }
        match std::fs::read_to_string(&snap) {
            Ok(expected) if expected == out => {}
            Ok(expected) => failures.push(format!(
                "{name}: rendered output differs from snapshot\n--- expected\n{expected}\n--- actual\n{out}"
            )),
            Err(_) => failures.push(format!("{name}: missing snapshot {}\n--- actual\n{out}", snap.display())),
        }
    }
    assert!(
        failures.is_empty(),
        "{}\n(re-bless with T2T_BLESS=1)",
        failures.join("\n\n")
    );
}

/// Rendered messages must not contain machine-specific absolute paths.
#[test]
fn snapshots_are_machine_independent() {
    let root = root().canonicalize().unwrap();
    for f in err_files() {
        let (out, _) = render(&f);
        assert!(
            !out.contains(&*root.to_string_lossy()),
            "{}: {out}",
            f.display()
        );
    }
}
