//! Every compile-level diagnostic has a broken netlist in `models/tests/err/compile_*.ron` with a
//! snapshot of the rendered message beside it (`compile_*.snap`): file, netlist path, line:col and
//! hint. Re-bless after an intended change with `T2T_BLESS=1 cargo test --test compile_errors`.
//! (Netlist-level diagnostics, `netlist_*`, are checked by `crates/netlist/tests`.)

use std::path::{Path, PathBuf};

fn err_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/tests/err")
}

/// Renders every diagnostic of loading and compiling `path`, with the path shown relative to the
/// workspace root so the snapshot does not depend on the checkout location.
/// Both compile entry points run: the borrowing one and the one that frees the netlist after
/// instantiation (`compile_owned`, what the command line uses) must report the same.
fn render(path: &Path) -> String {
    let rel = format!(
        "models/tests/err/{}",
        path.file_name().unwrap().to_string_lossy()
    );
    let text = std::fs::read_to_string(path).unwrap();
    let opts = t2t::CompileOptions::default();
    let shown = |result: Result<(), t2t::Failure>| match result {
        Ok(()) => String::from("(compiled without error)\n"),
        Err(f) => f.diagnostics.join("\n") + "\n",
    };
    let borrowed =
        shown(t2t::load_str(&rel, &text).and_then(|m| t2t::compile(&m, &opts).map(|_| ())));
    let owned =
        shown(t2t::load_string(&rel, text).and_then(|m| t2t::compile_owned(m, &opts).map(|_| ())));
    assert_eq!(
        borrowed,
        owned,
        "{}: compile and compile_owned report differently",
        path.display()
    );
    borrowed
}

#[test]
fn compile_diagnostics_match_their_snapshots() {
    let bless = std::env::var("T2T_BLESS").is_ok();
    let mut files: Vec<PathBuf> = std::fs::read_dir(err_dir())
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.starts_with("compile_") && name.ends_with(".ron")
        })
        .collect();
    files.sort();
    assert!(
        files.len() >= 13,
        "compile error corpus is missing files: {files:?}"
    );
    let mut failures = Vec::new();
    for f in &files {
        // A panic anywhere is a failure of its own, reported with the file.
        let got = std::panic::catch_unwind(|| render(f))
            .unwrap_or_else(|_| format!("PANIC on {}\n", f.display()));
        assert!(!got.contains("PANIC"), "{got}");
        assert!(
            !got.contains("(compiled without error)"),
            "{} compiled",
            f.display()
        );
        assert!(
            got.contains("models/tests/err/compile_"),
            "{}: no file position:\n{got}",
            f.display()
        );
        let snap = f.with_extension("snap");
        if bless {
            std::fs::write(&snap, &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&snap).unwrap_or_default();
        if want != got {
            failures.push(format!("--- {}\n+++ actual\n{got}", snap.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "snapshots differ (re-bless with T2T_BLESS=1):\n{}",
        failures.join("\n")
    );
}
