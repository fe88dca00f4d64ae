//! Simulation results as columns, and their file formats.
//!
//! [`Results`] holds one column per recorded variable (full netlist paths like `C1.v`) plus the
//! time column. It is written as CSV ([`Results::write_csv`], read back by [`Results::read_csv`])
//! or as a MATLAB v4 result file in the layout OpenModelica and Dymola use
//! ([`Results::write_mat4`]), which loads with `scipy.io.loadmat`, DyMat, OMPlot and Dymola.
//!
//! Only `std` is used here.
//!
//! ## CSV
//!
//! Header `time,<name>,...`, then one row per output time. Numbers are written in the shortest form
//! that parses back to the same `f64` (plain decimal for magnitudes in `[1e-3, 1e15)`, scientific
//! otherwise; `NaN`, `inf`, `-inf` for non-finite values), so a CSV round trip is exact.
//!
//! ## MAT v4 (OpenModelica / Dymola "binTrans" result layout)
//!
//! Little-endian MAT v4 matrices, each a 20-byte header (`type`, `mrows`, `ncols`, `imagf`,
//! `namlen`), the NUL-terminated name, then the data in column-major order. `type` is
//! `1000*M + 100*O + 10*P + T` with `M = 0` (little-endian IEEE), `P` the element type (0 double,
//! 2 int32, 5 uint8) and `T` (0 numeric, 1 text). The file holds, in order:
//!
//! | matrix        | type           | size                 | content |
//! |---------------|----------------|----------------------|---------|
//! | `Aclass`      | text (51)      | 4 x 11               | rows `Atrajectory`, `1.1`, (empty), `binTrans`, NUL-padded |
//! | `name`        | text (51)      | max name len x n     | one NUL-padded name per *column*; `time` first |
//! | `description` | text (51)      | max desc len x n     | `Simulation time [s]`, then `[unit]` per variable |
//! | `dataInfo`    | int32 (20)     | 4 x n                | per variable `[matrix, index, 0, extrapolation]`: time `[0, 1, 0, -1]`, variable *k* `[2, k+1, 0, 0]` |
//! | `data_1`      | double (0)     | 1 x 2                | time range `[t_start, t_stop]` (no constant parameters are written) |
//! | `data_2`      | double (0)     | (1 + vars) x times   | one column per output time: time, then each variable |
//!
//! `n` counts time plus the variables. With `scipy.io.loadmat(f, chars_as_strings=False)`,
//! `''.join(m['name'][:, j]).rstrip('\0')` is the name of signal `j` and `m['data_2'][j, :]` its
//! trajectory.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Simulation results: a time column and one column per recorded variable.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Results {
    /// Full netlist paths of the recorded variables, like `C1.v`.
    pub names: Vec<String>,
    /// SI unit of each variable (empty when dimensionless or unknown), same order as `names`.
    pub units: Vec<String>,
    /// Output times.
    pub time: Vec<f64>,
    /// One column per name, each as long as `time`.
    pub columns: Vec<Vec<f64>>,
}

impl Results {
    /// Empty results for the given variables. `units` is padded with empty strings (or truncated)
    /// to the length of `names`.
    pub fn new(names: Vec<String>, mut units: Vec<String>) -> Self {
        units.resize(names.len(), String::new());
        let columns = vec![Vec::new(); names.len()];
        Self {
            names,
            units,
            time: Vec::new(),
            columns,
        }
    }

    /// Appends the values of all variables at time `t`. Missing trailing values are recorded as
    /// NaN and extra values are ignored (`values` should have one entry per name).
    pub fn push_row(&mut self, t: f64, values: &[f64]) {
        debug_assert_eq!(values.len(), self.names.len(), "one value per variable");
        self.time.push(t);
        for (i, col) in self.columns.iter_mut().enumerate() {
            col.push(values.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Number of output times (rows).
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no output time was recorded.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The column of variable `name` (`"time"` gives the time column).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return Some(&self.columns[i]);
        }
        (name == "time").then_some(self.time.as_slice())
    }

    /// The unit of variable `name` (`"s"` for `"time"`).
    pub fn unit(&self, name: &str) -> Option<&str> {
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return Some(self.units.get(i).map_or("", String::as_str));
        }
        (name == "time").then_some("s")
    }

    /// The variables matching any of the glob `patterns` (`*` any run of characters, dots
    /// included; `?` one character), in their original order. No patterns selects everything.
    pub fn select(&self, patterns: &[String]) -> Results {
        if patterns.is_empty() {
            return self.clone();
        }
        let keep: Vec<usize> = (0..self.names.len())
            .filter(|&i| patterns.iter().any(|p| glob_match(p, &self.names[i])))
            .collect();
        Results {
            names: keep.iter().map(|&i| self.names[i].clone()).collect(),
            units: keep
                .iter()
                .map(|&i| self.units.get(i).cloned().unwrap_or_default())
                .collect(),
            time: self.time.clone(),
            columns: keep.iter().map(|&i| self.columns[i].clone()).collect(),
        }
    }

    /// Writes the results as CSV (see the [module docs](self)).
    pub fn write_csv(&self, path: &Path) -> io::Result<()> {
        let mut w = BufWriter::new(File::create(path)?);
        self.write_csv_to(&mut w)?;
        w.flush()
    }

    /// Writes the results as CSV to any writer.
    pub fn write_csv_to(&self, w: &mut dyn Write) -> io::Result<()> {
        w.write_all(b"time")?;
        for n in &self.names {
            w.write_all(b",")?;
            w.write_all(csv_field(n).as_bytes())?;
        }
        w.write_all(b"\n")?;
        let mut line = String::new();
        for (row, &t) in self.time.iter().enumerate() {
            line.clear();
            line.push_str(&format_f64(t));
            for col in &self.columns {
                line.push(',');
                line.push_str(&format_f64(col[row]));
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    }

    /// Reads a CSV file written by [`Results::write_csv`] (units are not stored in CSV and come
    /// back empty). Errors name the line and column.
    pub fn read_csv(path: &Path) -> Result<Results, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Self::parse_csv(&text).map_err(|e| format!("{}:{e}", path.display()))
    }

    /// Parses CSV text as written by [`Results::write_csv`]; errors start with `line:`.
    pub fn parse_csv(text: &str) -> Result<Results, String> {
        let mut lines = text.lines().enumerate();
        let header = loop {
            match lines.next() {
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((i, l)) => break (i, l),
                None => return Err("1: empty file, expected a `time,...` header".into()),
            }
        };
        let fields = split_csv(header.1).map_err(|e| format!("{}: {e}", header.0 + 1))?;
        if fields.first().map(|s| s.trim()) != Some("time") {
            return Err(format!(
                "{}: the first column must be `time`, found `{}`",
                header.0 + 1,
                fields.first().map_or("", |s| s.as_str())
            ));
        }
        let names: Vec<String> = fields[1..].iter().map(|s| s.trim().to_string()).collect();
        let mut r = Results::new(names, Vec::new());
        let mut values = Vec::with_capacity(r.names.len());
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').collect();
            if cells.len() != r.names.len() + 1 {
                return Err(format!(
                    "{}: expected {} values, found {}",
                    i + 1,
                    r.names.len() + 1,
                    cells.len()
                ));
            }
            values.clear();
            for (c, cell) in cells.iter().enumerate() {
                let v = parse_f64(cell.trim()).ok_or_else(|| {
                    format!("{}:{}: `{}` is not a number", i + 1, c + 1, cell.trim())
                })?;
                values.push(v);
            }
            r.push_row(values[0], &values[1..]);
        }
        Ok(r)
    }

    /// Writes a MATLAB v4 result file in the OpenModelica/Dymola layout (see the
    /// [module docs](self)).
    pub fn write_mat4(&self, path: &Path) -> io::Result<()> {
        let mut w = BufWriter::new(File::create(path)?);
        self.write_mat4_to(&mut w)?;
        w.flush()
    }

    /// Writes the MAT v4 result layout to any writer.
    pub fn write_mat4_to(&self, w: &mut dyn Write) -> io::Result<()> {
        let n = self.names.len() + 1;
        // Aclass: 4 x 11 text, column-major.
        let aclass_rows = ["Atrajectory", "1.1", "", "binTrans"];
        write_text_matrix(w, "Aclass", &aclass_rows, Some(11), 0)?;

        let mut names: Vec<&str> = Vec::with_capacity(n);
        names.push("time");
        names.extend(self.names.iter().map(String::as_str));
        write_text_columns(w, "name", &names)?;

        let mut descs: Vec<String> = Vec::with_capacity(n);
        descs.push("Simulation time [s]".into());
        for i in 0..self.names.len() {
            let u = self.units.get(i).map_or("", String::as_str);
            descs.push(if u.is_empty() {
                String::new()
            } else {
                format!("[{u}]")
            });
        }
        let desc_refs: Vec<&str> = descs.iter().map(String::as_str).collect();
        write_text_columns(w, "description", &desc_refs)?;

        let mut info: Vec<i32> = Vec::with_capacity(4 * n);
        info.extend_from_slice(&[0, 1, 0, -1]);
        for k in 0..self.names.len() {
            let index = i32::try_from(k + 2).map_err(|_| too_big())?;
            info.extend_from_slice(&[2, index, 0, 0]);
        }
        write_header(w, "dataInfo", 20, 4, n)?;
        for v in info {
            w.write_all(&v.to_le_bytes())?;
        }

        let t0 = self.time.first().copied().unwrap_or(0.0);
        let t1 = self.time.last().copied().unwrap_or(t0);
        write_header(w, "data_1", 0, 1, 2)?;
        w.write_all(&t0.to_le_bytes())?;
        w.write_all(&t1.to_le_bytes())?;

        write_header(w, "data_2", 0, n, self.time.len())?;
        let mut buf = Vec::with_capacity(8 * n);
        for (row, &t) in self.time.iter().enumerate() {
            buf.clear();
            buf.extend_from_slice(&t.to_le_bytes());
            for col in &self.columns {
                buf.extend_from_slice(&col[row].to_le_bytes());
            }
            w.write_all(&buf)?;
        }
        Ok(())
    }
}

/// Whether `name` matches the glob `pattern`: `*` matches any run of characters (dots included),
/// `?` exactly one character, everything else itself.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let s: Vec<char> = name.chars().collect();
    // Iterative matcher with backtracking to the last `*` (linear in practice).
    let (mut pi, mut si) = (0usize, 0usize);
    let mut star: Option<(usize, usize)> = None;
    while si < s.len() {
        if pi < p.len() && (p[pi] == '?' || p[pi] == s[si]) {
            pi += 1;
            si += 1;
        } else if pi < p.len() && p[pi] == '*' {
            star = Some((pi, si));
            pi += 1;
        } else if let Some((sp, ss)) = star {
            pi = sp + 1;
            si = ss + 1;
            star = Some((sp, ss + 1));
        } else {
            return false;
        }
    }
    while pi < p.len() && p[pi] == '*' {
        pi += 1;
    }
    pi == p.len()
}

/// Formats `x` in the shortest text that parses back to exactly `x`.
pub fn format_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else if x == 0.0 || (1e-3..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn parse_f64(s: &str) -> Option<f64> {
    match s {
        "NaN" | "nan" => Some(f64::NAN),
        "inf" | "+inf" | "Inf" | "Infinity" => Some(f64::INFINITY),
        "-inf" | "-Inf" | "-Infinity" => Some(f64::NEG_INFINITY),
        _ => s.parse().ok(),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn split_csv(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            c => cur.push(c),
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    out.push(cur);
    Ok(out)
}

fn too_big() -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, "too large for a MAT v4 file")
}

fn dim(x: usize) -> io::Result<i32> {
    i32::try_from(x).map_err(|_| too_big())
}

fn write_header(
    w: &mut dyn Write,
    name: &str,
    ty: i32,
    rows: usize,
    cols: usize,
) -> io::Result<()> {
    let namlen = dim(name.len() + 1)?;
    for v in [ty, dim(rows)?, dim(cols)?, 0, namlen] {
        w.write_all(&v.to_le_bytes())?;
    }
    w.write_all(name.as_bytes())?;
    w.write_all(&[0])
}

/// A text matrix with one string per row (`Aclass`), padded with `pad` to `width` columns.
fn write_text_matrix(
    w: &mut dyn Write,
    name: &str,
    rows: &[&str],
    width: Option<usize>,
    pad: u8,
) -> io::Result<()> {
    let width = width.unwrap_or_else(|| rows.iter().map(|r| r.len()).max().unwrap_or(0));
    write_header(w, name, 51, rows.len(), width)?;
    let mut data = Vec::with_capacity(rows.len() * width);
    for c in 0..width {
        for r in rows {
            data.push(*r.as_bytes().get(c).unwrap_or(&pad));
        }
    }
    w.write_all(&data)
}

/// A text matrix with one NUL-padded string per column ("binTrans" `name` / `description`).
fn write_text_columns(w: &mut dyn Write, name: &str, cols: &[&str]) -> io::Result<()> {
    let len = cols.iter().map(|c| c.len()).max().unwrap_or(0).max(1);
    write_header(w, name, 51, len, cols.len())?;
    let mut data = vec![0u8; len * cols.len()];
    for (j, c) in cols.iter().enumerate() {
        data[j * len..j * len + c.len()].copy_from_slice(c.as_bytes());
    }
    w.write_all(&data)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Results {
        let mut r = Results::new(
            vec!["C1.v".into(), "R1.i".into(), "hx.node[2].T".into()],
            vec!["V".into(), "A".into()],
        );
        r.push_row(0.0, &[0.0, 1e-3, 300.0]);
        r.push_row(0.1, &[1.0 / 3.0, -2.5e-300, f64::NAN]);
        r.push_row(0.2, &[f64::INFINITY, 1e20, 123456.789]);
        r
    }

    #[test]
    fn new_pads_units_and_columns() {
        let r = sample();
        assert_eq!(r.units, vec!["V", "A", ""]);
        assert_eq!(r.len(), 3);
        assert_eq!(r.column("R1.i").unwrap()[0], 1e-3);
        assert_eq!(r.column("time").unwrap(), &[0.0, 0.1, 0.2]);
        assert_eq!(r.unit("C1.v"), Some("V"));
        assert!(r.column("nope").is_none());
    }

    #[test]
    fn glob() {
        assert!(glob_match("C1.*", "C1.v"));
        assert!(!glob_match("C1.*", "C10.v"));
        assert!(glob_match("*.T", "hx.node[2].T"));
        assert!(glob_match("*", ""));
        assert!(glob_match("R?.i", "R1.i"));
        assert!(!glob_match("R?.i", "R12.i"));
        assert!(glob_match("a*b*c", "axxbyyc"));
        assert!(!glob_match("a*b*c", "axxbyy"));
        assert!(glob_match("**x", "yx"));
    }

    #[test]
    fn select_keeps_order() {
        let r = sample().select(&["*.T".into(), "C1.*".into()]);
        assert_eq!(r.names, vec!["C1.v", "hx.node[2].T"]);
        assert_eq!(r.units, vec!["V", ""]);
        assert_eq!(r.columns.len(), 2);
        assert_eq!(r.time.len(), 3);
        assert_eq!(sample().select(&[]).names, sample().names);
        assert!(sample().select(&["zzz".into()]).names.is_empty());
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let r = sample();
        let mut buf = Vec::new();
        r.write_csv_to(&mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        assert!(text.starts_with("time,C1.v,R1.i,hx.node[2].T\n"), "{text}");
        let back = Results::parse_csv(&text).unwrap();
        assert_eq!(back.names, r.names);
        assert_eq!(back.time, r.time);
        for (a, b) in back.columns.iter().zip(&r.columns) {
            for (x, y) in a.iter().zip(b) {
                assert!(x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()));
            }
        }
    }

    #[test]
    fn csv_errors_have_lines() {
        assert!(Results::parse_csv("").unwrap_err().contains("empty"));
        assert!(Results::parse_csv("t,a\n").unwrap_err().contains("time"));
        let e = Results::parse_csv("time,a\n0,1\n1\n").unwrap_err();
        assert!(e.starts_with("3:"), "{e}");
        let e = Results::parse_csv("time,a\n0,x\n").unwrap_err();
        assert!(e.starts_with("2:2:"), "{e}");
    }

    #[test]
    fn format_round_trips() {
        for x in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            -1e16,
            1e-5,
        ] {
            let s = format_f64(x);
            assert_eq!(parse_f64(&s).unwrap().to_bits(), x.to_bits(), "{s}");
        }
    }

    fn read_i32(b: &[u8], at: usize) -> i32 {
        i32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn mat4_layout() {
        let r = sample();
        let mut b = Vec::new();
        r.write_mat4_to(&mut b).unwrap();
        // Aclass header.
        assert_eq!(read_i32(&b, 0), 51);
        assert_eq!(read_i32(&b, 4), 4);
        assert_eq!(read_i32(&b, 8), 11);
        assert_eq!(read_i32(&b, 16), 7);
        assert_eq!(&b[20..27], b"Aclass\0");
        assert_eq!(&b[27..31], b"A1\0b");
        // Walk all matrices and check names and sizes.
        let mut at = 0;
        let mut seen = Vec::new();
        while at < b.len() {
            let ty = read_i32(&b, at);
            let rows = read_i32(&b, at + 4) as usize;
            let cols = read_i32(&b, at + 8) as usize;
            let namlen = read_i32(&b, at + 16) as usize;
            let name = std::str::from_utf8(&b[at + 20..at + 20 + namlen - 1]).unwrap();
            let elem = match ty {
                0 => 8,
                20 => 4,
                51 => 1,
                _ => panic!("type {ty}"),
            };
            seen.push((name.to_string(), rows, cols));
            at += 20 + namlen + rows * cols * elem;
        }
        assert_eq!(at, b.len());
        let names: Vec<&str> = seen.iter().map(|s| s.0.as_str()).collect();
        assert_eq!(
            names,
            [
                "Aclass",
                "name",
                "description",
                "dataInfo",
                "data_1",
                "data_2"
            ]
        );
        assert_eq!((seen[1].1, seen[1].2), (12, 4)); // "hx.node[2].T" is 12 chars
        assert_eq!((seen[3].1, seen[3].2), (4, 4));
        assert_eq!((seen[5].1, seen[5].2), (4, 3));
        // Last double written is the last value of the last column.
        let last = f64::from_le_bytes(b[b.len() - 8..].try_into().unwrap());
        assert_eq!(last, 123456.789);
    }

    #[test]
    fn empty_results_write() {
        let r = Results::new(vec![], vec![]);
        let mut b = Vec::new();
        r.write_mat4_to(&mut b).unwrap();
        r.write_csv_to(&mut b).unwrap();
        assert!(!b.is_empty());
    }
}
