//! Random mutations of the example files never panic the loader or the renderer.

use std::path::PathBuf;
use t2t_netlist::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

const PIECES: &[&str] = &[
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ":",
    ",",
    "\"",
    "\\",
    "/*",
    "*/",
    "//",
    "\n",
    " ",
    "=",
    ".",
    "-",
    "1e",
    "0x",
    "r#\"",
    "\"#",
    "Some(",
    "None",
    "true",
    "type",
    "file",
    "\u{e9}",
    "\u{1F600}",
    "'",
    "[0]",
    "..",
    "\\u{",
    "#",
    "inf",
    "NaN",
    "Model",
    "params: {}",
    "\"a\": 1,",
];

fn mutate(rng: &mut Rng, text: &str) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    for _ in 0..1 + rng.below(4) {
        let n = chars.len();
        let at = rng.below(n + 1);
        match rng.below(5) {
            0 if n > 0 => {
                let len = 1 + rng.below(8.min(n - at.min(n - 1)));
                let a = at.min(n - 1);
                chars.drain(a..(a + len).min(n));
            }
            1 => {
                let p = PIECES[rng.below(PIECES.len())];
                for (k, c) in p.chars().enumerate() {
                    chars.insert(at + k, c);
                }
            }
            2 if n > 1 => {
                let b = rng.below(n);
                chars.swap(at.min(n - 1), b);
            }
            3 if n > 0 => {
                let a = at.min(n - 1);
                let len = 1 + rng.below(40.min(n - a));
                let piece: Vec<char> = chars[a..a + len].to_vec();
                let dst = rng.below(chars.len() + 1);
                for (k, c) in piece.into_iter().enumerate() {
                    chars.insert(dst + k, c);
                }
            }
            _ => {
                chars.truncate(at);
            }
        }
    }
    chars.into_iter().collect()
}

#[test]
fn random_mutations_never_panic() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/tests");
    let mut files = Vec::new();
    for sub in ["ok", "err"] {
        for e in std::fs::read_dir(root.join(sub)).unwrap().flatten() {
            let p = e.path();
            let n = p.file_name().unwrap().to_string_lossy().to_string();
            if n.starts_with("netlist_") && n.ends_with(".ron") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(!files.is_empty());
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut count = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for _ in 0..100 {
            let m = mutate(&mut rng, &text);
            let name = f.to_string_lossy().to_string();
            let (net, diags) = load_str(&name, &m);
            let sources = net.as_ref().map(|n| n.sources.clone()).unwrap_or_default();
            let _ = render_all(&diags, &sources);
            if let Some(n) = &net {
                // exercise the string-offset helper on every equation
                for mf in &n.files {
                    for t in &mf.types {
                        for e in t.equations.iter().chain(&t.initial_equations) {
                            for off in 0..e.text.len() + 2 {
                                let s = e.span.offset_within_string(&n.sources, off);
                                let _ = n.sources.line_col(s);
                            }
                        }
                    }
                }
            }
            count += 1;
        }
    }
    assert!(count >= 300, "only {count} mutations");
}

#[test]
fn pathological_inputs_never_panic() {
    let deep = "[".repeat(10_000);
    let deep2 = format!("Model(doc: {}1{})", "(".repeat(500), ")".repeat(500));
    let cases: Vec<String> = vec![
        String::new(),
        " ".into(),
        "/*".into(),
        "\"".into(),
        "r#\"".into(),
        "\"\\u{ffffffff}\"".into(),
        "\"\\x\u{e9}\"".into(),
        deep,
        deep2,
        "Model(components: {\"a\": (file: \"\")})".into(),
        "Model(components: {\"a\": (file: \"/\")})".into(),
        "Model(components: {\"a\": (file: \".\")})".into(),
        "1e999999".into(),
        "-".into(),
        "Model(connections: [[\"\u{e9}.p\", \"\"]])".into(),
        "\u{feff}Model()".into(),
    ];
    for c in &cases {
        let (net, diags) = load_str("models/tests/err/inline.ron", c);
        let sources = net.map(|n| n.sources).unwrap_or_default();
        let _ = render_all(&diags, &sources);
    }
}
