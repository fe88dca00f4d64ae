//! Pump-map tables: inline list parameters or a CSV file, checked with errors naming the file
//! and the cell.

use std::path::Path;

use t2t_domain::{BuildError, Builder};
use t2t_expr::{Extrapolation, Table2D};

use crate::util::invalid;

/// A map `f(x1, x2)` on a grid, row-major (`f[i*x2.len() + j] = f(x1[i], x2[j])`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Grid {
    /// First axis (rows).
    pub x1: Vec<f64>,
    /// Second axis (columns).
    pub x2: Vec<f64>,
    /// Values, row-major.
    pub f: Vec<f64>,
}

/// Parses a CSV map: `#` comments; the first other line is a header whose first cell is a label
/// and whose other cells are the column breakpoints (x2); every following line is a row
/// breakpoint (x1) followed by one value per column.
pub(crate) fn parse_csv(text: &str, file: &str) -> Result<Grid, String> {
    let mut x1 = Vec::new();
    let mut x2: Option<Vec<f64>> = None;
    let mut f = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let row = ln + 1;
        let num = |c: usize, s: &str| -> Result<f64, String> {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "{file}: line {row}, column {}: `{s}` is not a finite number",
                        c + 1
                    )
                })
        };
        match &x2 {
            None => {
                if cells.len() < 2 {
                    return Err(format!(
                        "{file}: line {row}: header needs a label and at least one column breakpoint"
                    ));
                }
                let mut v = Vec::new();
                for (c, s) in cells.iter().enumerate().skip(1) {
                    v.push(num(c, s)?);
                }
                x2 = Some(v);
            }
            Some(h) => {
                if cells.len() != h.len() + 1 {
                    return Err(format!(
                        "{file}: line {row}: {} cells, expected {} (row breakpoint + one per column)",
                        cells.len(),
                        h.len() + 1
                    ));
                }
                x1.push(num(0, cells[0])?);
                for (c, s) in cells.iter().enumerate().skip(1) {
                    f.push(num(c, s)?);
                }
            }
        }
    }
    let x2 = x2.ok_or_else(|| format!("{file}: no header line"))?;
    if x1.is_empty() {
        return Err(format!("{file}: no data rows"));
    }
    Ok(Grid { x1, x2, f })
}

/// Parses a RON map file `(pr: [...], speed: [...], m_flow: [[...], ...])`: `pr` the row
/// breakpoints, `speed` the column breakpoints, `m_flow` one list per row (`//` comments).
/// A small hand parser of exactly this shape (no RON dependency).
pub(crate) fn parse_ron(text: &str, file: &str) -> Result<Grid, String> {
    let clean: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let body = clean.trim();
    let body = body
        .strip_prefix('(')
        .and_then(|b| b.strip_suffix(')'))
        .ok_or_else(|| {
            format!("{file}: expected `(pr: [...], speed: [...], m_flow: [[...], ...])`")
        })?;
    let field = |key: &str| -> Result<&str, String> {
        let mut at = 0;
        while let Some(i) = body[at..].find(key) {
            let k = at + i;
            let before_ok = k == 0
                || !body.as_bytes()[k - 1].is_ascii_alphanumeric()
                    && body.as_bytes()[k - 1] != b'_';
            let rest = body[k + key.len()..].trim_start();
            if before_ok && rest.starts_with(':') {
                let rest = rest[1..].trim_start();
                if !rest.starts_with('[') {
                    return Err(format!("{file}: `{key}` must be a list"));
                }
                let mut depth = 0;
                for (j, c) in rest.char_indices() {
                    match c {
                        '[' => depth += 1,
                        ']' => {
                            depth -= 1;
                            if depth == 0 {
                                return Ok(&rest[1..j]);
                            }
                        }
                        _ => {}
                    }
                }
                return Err(format!("{file}: unbalanced brackets in `{key}`"));
            }
            at = k + key.len();
        }
        Err(format!("{file}: missing field `{key}`"))
    };
    let numbers = |what: &str, s: &str| -> Result<Vec<f64>, String> {
        s.split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .enumerate()
            .map(|(i, x)| {
                x.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        format!(
                            "{file}: {what}, entry {}: `{x}` is not a finite number",
                            i + 1
                        )
                    })
            })
            .collect()
    };
    let x1 = numbers("pr", field("pr")?)?;
    let x2 = numbers("speed", field("speed")?)?;
    let rows = field("m_flow")?;
    let mut f = Vec::new();
    let mut n_rows = 0;
    let mut rest = rows;
    while let Some(i) = rest.find('[') {
        let j = rest[i..]
            .find(']')
            .ok_or_else(|| format!("{file}: unbalanced brackets in `m_flow`"))?;
        n_rows += 1;
        let row = numbers(&format!("m_flow row {n_rows}"), &rest[i + 1..i + j])?;
        if row.len() != x2.len() {
            return Err(format!(
                "{file}: m_flow row {n_rows} has {} values, expected {} (one per speed)",
                row.len(),
                x2.len()
            ));
        }
        f.extend(row);
        rest = &rest[i + j + 1..];
    }
    if n_rows != x1.len() {
        return Err(format!(
            "{file}: m_flow has {n_rows} rows, expected {} (one per pr)",
            x1.len()
        ));
    }
    Ok(Grid { x1, x2, f })
}

/// Checks the grid: axes strictly increasing, sizes consistent, values finite, and values
/// non-increasing along the first axis (`decreasing_in_x1`, e.g. pump flow vs pressure ratio).
/// `what` names the source (file or parameters) in messages.
pub(crate) fn check_grid(g: &Grid, what: &str, decreasing_in_x1: bool) -> Result<(), String> {
    for (axis, v) in [("row (first-axis)", &g.x1), ("column (second-axis)", &g.x2)] {
        if v.is_empty() {
            return Err(format!("{what}: {axis} breakpoints are empty"));
        }
        for i in 1..v.len() {
            if v[i] <= v[i - 1] {
                return Err(format!(
                    "{what}: {axis} breakpoints must strictly increase: entry {} ({}) is not greater than entry {} ({})",
                    i + 1,
                    v[i],
                    i,
                    v[i - 1]
                ));
            }
        }
    }
    let n2 = g.x2.len();
    if g.f.len() != g.x1.len() * n2 {
        return Err(format!(
            "{what}: {} values for a {} x {} grid",
            g.f.len(),
            g.x1.len(),
            n2
        ));
    }
    if let Some(i) = g.f.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "{what}: value at row {}, column {} is not finite",
            i / n2 + 1,
            i % n2 + 1
        ));
    }
    if decreasing_in_x1 {
        for i in 1..g.x1.len() {
            for j in 0..n2 {
                if g.f[i * n2 + j] > g.f[(i - 1) * n2 + j] {
                    return Err(format!(
                        "{what}: not monotone: value at row {}, column {} ({}) exceeds the one above it ({}); flow must not increase with pressure ratio",
                        i + 1,
                        j + 1,
                        g.f[i * n2 + j],
                        g.f[(i - 1) * n2 + j]
                    ));
                }
            }
        }
    }
    Ok(())
}

/// The pump map of a component: from `map_file` (`.ron` as [`parse_ron`], otherwise CSV;
/// absolute or relative to the current directory) when that text parameter is not empty, else from the list parameters `pr`,
/// `speed` and `m_flow_map` (row-major: one row per pressure ratio).
pub(crate) fn pump_map(b: &Builder<'_>) -> Result<Table2D, BuildError> {
    let file = b.text("map_file")?.to_string();
    let g = if file.is_empty() {
        Grid {
            x1: b.list("pr")?.to_vec(),
            x2: b.list("speed")?.to_vec(),
            f: b.list("m_flow_map")?.to_vec(),
        }
    } else {
        let text = std::fs::read_to_string(Path::new(&file))
            .map_err(|e| invalid("map_file", format!("cannot read `{file}`: {e}")))?;
        if file.ends_with(".ron") {
            parse_ron(&text, &file).map_err(|m| invalid("map_file", m))?
        } else {
            parse_csv(&text, &file).map_err(|m| invalid("map_file", m))?
        }
    };
    let what = if file.is_empty() {
        "pump map (params pr, speed, m_flow_map)".to_string()
    } else {
        file.clone()
    };
    let param = if file.is_empty() {
        "m_flow_map"
    } else {
        "map_file"
    };
    check_grid(&g, &what, true).map_err(|m| invalid(param, m))?;
    Table2D::new(g.x1, g.x2, g.f, Extrapolation::Linear)
        .map_err(|e| invalid(param, format!("{what}: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_parses_and_errors_name_the_cell() {
        let g = parse_csv(
            "# map\npr, 1000, 2000\n1.0, 1.0, 2.0\n2.0, 0.5, 1.5\n",
            "m.csv",
        )
        .unwrap();
        assert_eq!(g.x1, vec![1.0, 2.0]);
        assert_eq!(g.x2, vec![1000.0, 2000.0]);
        assert_eq!(g.f, vec![1.0, 2.0, 0.5, 1.5]);
        check_grid(&g, "m.csv", true).unwrap();
        let e = parse_csv("pr, 1000\n1.0, x\n", "m.csv").unwrap_err();
        assert!(e.contains("m.csv: line 2, column 2"), "{e}");
        let e = parse_csv("pr, 1000, 2000\n1.0, 1.0\n", "m.csv").unwrap_err();
        assert!(e.contains("line 2"), "{e}");
        let g = parse_csv("pr, 1000\n2.0, 1.0\n1.0, 2.0\n", "m.csv").unwrap();
        let e = check_grid(&g, "m.csv", true).unwrap_err();
        assert!(e.contains("strictly increase: entry 2"), "{e}");
        let r = parse_ron(
            "// map\n(pr: [1.0, 2.0], speed: [1000, 2000], m_flow: [[1.0, 2.0], [0.5, 1.5]])",
            "m.ron",
        )
        .unwrap();
        assert_eq!(
            r,
            parse_csv("pr, 1000, 2000\n1.0, 1.0, 2.0\n2.0, 0.5, 1.5\n", "m.csv").unwrap()
        );
        let e = parse_ron(
            "(pr: [1.0, 2.0], speed: [1], m_flow: [[1.0], [x]])",
            "m.ron",
        )
        .unwrap_err();
        assert!(e.contains("m.ron: m_flow row 2, entry 1"), "{e}");
        let e = parse_ron(
            "(pr: [1.0, 2.0], speed: [1, 2], m_flow: [[1.0, 2.0]])",
            "m.ron",
        )
        .unwrap_err();
        assert!(e.contains("1 rows, expected 2"), "{e}");
        let g = parse_csv("pr, 1000\n1.0, 1.0\n2.0, 2.0\n", "m.csv").unwrap();
        let e = check_grid(&g, "m.csv", true).unwrap_err();
        assert!(e.contains("row 2, column 1"), "{e}");
    }
}
